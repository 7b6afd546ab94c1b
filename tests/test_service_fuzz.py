"""Property-based fuzzing of the HTTP API with schemathesis, from the app's own OpenAPI
schema: valid and invalid requests for every operation; no 5xx, and every response
(status code, content type, body) as the schema documents it."""

from __future__ import annotations

from collections import Counter
from typing import Any

import schemathesis
from hypothesis import HealthCheck, given, settings
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)

from service.app import create_app
from service.settings import Settings

#: generated requests per operation and generation mode
EXAMPLES = 120
MIN_REQUESTS = 1000
CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
]


def _fuzz(operation: Any, mode: GenerationMode, sent: Counter[str], statuses: Counter[int]) -> None:
    """EXAMPLES requests of one operation and mode; the checks raise on a failure."""
    name = f"{operation.method.upper()} {operation.path}"

    @given(case=operation.as_strategy(generation_mode=mode))
    @settings(
        max_examples=EXAMPLES,
        derandomize=True,  # the same requests in every run
        deadline=None,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    def fuzz(case: schemathesis.Case) -> None:
        response = case.call_and_validate(checks=CHECKS)
        sent[name] += 1
        statuses[response.status_code] += 1

    try:
        fuzz()
    except Unsatisfiable:
        # an operation without inputs (GET /healthz) has no invalid request
        assert mode is GenerationMode.NEGATIVE


def test_generated_requests_get_no_5xx_and_answers_that_match_the_schema() -> None:
    # small work limits: a generated case or sweep is refused (422) or runs in milliseconds,
    # so that no request can end in 504; one worker with a deep queue, so no 503
    app = create_app(Settings(sim_max_work=3000, sim_max_rows=2000, sweep_max_work=3000, queue=64))
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)
    sent: Counter[str] = Counter()
    statuses: Counter[int] = Counter()
    for result in schema.get_all_operations():
        for mode in GenerationMode:
            _fuzz(result.ok(), mode, sent, statuses)
    total = sum(sent.values())
    print(f"schemathesis: {total} requests; by operation {dict(sent)}; by status {dict(statuses)}")
    assert total >= MIN_REQUESTS
    assert not [s for s in statuses if s >= 500]
    assert statuses[200] > 0 and statuses[422] > 0  # both sides of validation were reached
