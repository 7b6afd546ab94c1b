"""Property-based fuzzing of the HTTP API with schemathesis, from the app's own OpenAPI
schema and the examples in it (service/examples.py: contacts, the cheapest bundled
cases, sweeps of them), in three phases:

1. **examples**: schemathesis' examples phase; every documented example is accepted.
2. **positive, negative**: schemathesis' generation from the schema, valid and
   invalid requests for every operation (schemathesis means to put a schema example in
   a fifth of its valid bodies, and does in far fewer in these derandomised runs; the
   rest are mostly refused before they reach the model).
3. **seeded**: the documented examples, a few of their values changed by Hypothesis (a
   number scaled or set, a switch flipped, a string swapped for one the same key has in
   another bundled case, an entry dropped), sent as schemathesis cases: requests near
   valid ones, most of which the model runs, some refused.

In every phase no answer is a 5xx and every status code, content type and body is as
the schema documents it. Of the generated requests (2 and 3) at least 30 % are
accepted (2xx). The work is bounded: the limits are set from the examples (a run or a
sweep may cost twice the dearest example, more is refused with 422 before any work),
and the whole test's CPU time is asserted.
"""

from __future__ import annotations

import copy
import json
import time
from collections import Counter
from collections.abc import Iterator
from typing import Any

import pytest
import schemathesis
from fastapi import FastAPI
from hypothesis import HealthCheck, assume, find, given, settings
from hypothesis import strategies as st
from hypothesis.errors import Unsatisfiable
from schemathesis import GenerationMode
from schemathesis.checks import (
    content_type_conformance,
    negative_data_rejection,
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)

from refmodel.case.files import bundled_cases, load_case_data, parse_case
from service import examples
from service.app import create_app
from service.schemas import SweepRequest
from service.settings import Settings
from service.sweep import axis_specs, planned_members

CHECKS = [
    not_a_server_error,
    status_code_conformance,
    content_type_conformance,
    response_schema_conformance,
    negative_data_rejection,  # a request schemathesis made invalid is refused
]
#: generated requests per operation and generation mode (fuzzing), and per operation
#: (seeded): fewer where a request costs more (generating a case, running it)
FUZZ = {"/v1/wear": 60, "/v1/wear/batch": 60}
FUZZ_DEFAULT = 30
SEEDED = {
    "/v1/wear": 300,
    "/v1/wear/batch": 200,
    "/v1/simulate": 80,
    "/v1/sweep": 50,
}
MIN_ACCEPTED = 0.30
#: the phases of the generated requests
GENERATED = {GenerationMode.POSITIVE.value, GenerationMode.NEGATIVE.value, "seeded"}
#: CPU seconds the whole test may take (20 to 30 on the development machine)
MAX_CPU_S = 150.0

HYPOTHESIS = settings(
    derandomize=True,  # the same requests in every run
    deadline=None,
    database=None,
    suppress_health_check=list(HealthCheck),
)

Where = tuple[str | int, ...]  # a leaf's path in a JSON value
Tally = Counter[tuple[str, str, int]]  # (phase, operation, status) -> requests


# -- the limits, from the examples ---------------------------------------------------


def _particle_steps(body: dict[str, Any]) -> int:
    case = parse_case(body["case"])
    return len(case.bodies) * case.simulation.steps


def _sweep_size(body: dict[str, Any]) -> tuple[int, int]:
    """(members, steps of a member) of a sweep example."""
    req = SweepRequest.model_validate(body)
    return planned_members(axis_specs(req), req.combine), req.case.simulation.steps


def bounded_settings() -> Settings:
    """Limits that let every example run and refuse (422, before any work) a request
    that would cost more than twice the dearest one; one worker and a deep queue, so
    that no request gets a 503."""
    # the cases /v1/cases/{name}/run offers (examples.RUN_NAMES) are among these
    runs = [_particle_steps(e["value"]) for e in examples.SIMULATE.values()]
    sweeps = [_sweep_size(e["value"]) for e in examples.SWEEP.values()]
    members = max(m for m, _ in sweeps)
    steps = max(s for _, s in sweeps)
    return Settings(
        sim_max_work=2 * max(runs),
        sim_max_rows=2000,
        sweep_max_members=2 * members,
        sweep_max_steps=2 * steps,
        sweep_max_work=2 * max(m * s for m, s in sweeps),
        queue=64,
    )


# -- the examples as documented ------------------------------------------------------


def documented(spec: dict[str, Any], path: str, method: str) -> dict[str, list[Any]]:
    """The operation's examples in the OpenAPI document: the request body's and each
    path parameter's, by ``"body"`` or the parameter's name."""
    op = spec["paths"][path][method.lower()]
    found: dict[str, list[Any]] = {}
    content = op.get("requestBody", {}).get("content", {}).get("application/json", {})
    if "examples" in content:
        found["body"] = [e["value"] for e in content["examples"].values()]
    for parameter in op.get("parameters", []):
        if parameter["in"] == "path" and "examples" in parameter:
            found[parameter["name"]] = [e["value"] for e in parameter["examples"].values()]
    return found


# -- the seeded phase: examples with a few values changed ----------------------------

DROP = object()  # a change that removes the entry
#: factors a number is scaled by: its sign flipped, zeroed, near itself, far from it
FACTORS = [-1.0, 0.0, 1e-3, 0.1, 0.5, 0.9, 0.999, 1.001, 1.1, 2.0, 10.0]
#: values a zero becomes (m, m/s, rad/s, ...: the examples' zeros are offsets and
#: vector components)
FROM_ZERO = [-1e-3, 1e-6, 1e-3, 1.0]


def leaves(value: Any, path: Where = ()) -> Iterator[tuple[Where, Any]]:
    """(path, value) of every number, boolean and string in a JSON value."""
    if isinstance(value, dict):
        for key, item in value.items():
            yield from leaves(item, (*path, key))
    elif isinstance(value, list):
        for k, item in enumerate(value):
            yield from leaves(item, (*path, k))
    else:
        yield path, value


def vocabulary(bodies: list[Any]) -> dict[str, set[str]]:
    """Every string each key takes in ``bodies`` and in the bundled cases' files."""
    words: dict[str, set[str]] = {}
    files = [load_case_data(path)[1] for path in bundled_cases()]
    for body in [*bodies, *files]:
        for path, value in leaves(body):
            key = next((p for p in reversed(path) if isinstance(p, str)), "")
            if isinstance(value, str):
                words.setdefault(key, set()).add(value)
    return words


def change(path: Where, value: Any, words: dict[str, set[str]]) -> st.SearchStrategy[Any]:
    """A new value for one leaf, or DROP."""
    if isinstance(value, bool):
        new: st.SearchStrategy[Any] = st.just(not value)
    elif isinstance(value, int):
        new = st.sampled_from([value - 1, value + 1, value + 2, 0])
    elif isinstance(value, float) and value == 0.0:
        new = st.sampled_from(FROM_ZERO)
    elif isinstance(value, float):
        factor = st.sampled_from(FACTORS) | st.floats(0.25, 4.0)
        new = factor.map(lambda f: value * f)
    elif isinstance(value, str):
        key = next((p for p in reversed(path) if isinstance(p, str)), "")
        new = st.sampled_from(sorted(words.get(key, {value}) | {value}))
    else:
        new = st.just(value)
    # one change in ten drops the entry: most drops are refused (a required field)
    return st.integers(0, 9).flatmap(lambda k: st.just(DROP) if k == 0 else new)


def apply(body: Any, changes: dict[Where, Any]) -> Any:
    """A copy of ``body`` with the changes made (the last list entries first, so that a
    dropped entry does not move another's index)."""
    out = copy.deepcopy(body)
    for path in sorted(changes, key=lambda p: [(isinstance(x, int), x) for x in p], reverse=True):
        node = out
        for part in path[:-1]:
            node = node[part]
        if changes[path] is DROP:
            del node[path[-1]]
        else:
            node[path[-1]] = changes[path]
    return out


def seeded(bodies: list[Any], words: dict[str, set[str]]) -> st.SearchStrategy[Any]:
    """One of ``bodies`` with one or two of its leaves changed."""

    @st.composite
    def draw(data: st.DrawFn) -> Any:
        body = data(st.sampled_from(bodies))
        found = list(leaves(body))
        picked = data(st.lists(st.sampled_from(found), min_size=1, max_size=2, unique=True))
        return apply(body, {path: data(change(path, value, words)) for path, value in picked})

    return draw()


# -- the phases ----------------------------------------------------------------------


def _send(case: schemathesis.Case, phase: str, name: str, tally: Tally) -> int:
    response = case.call_and_validate(checks=CHECKS)
    tally[phase, name, response.status_code] += 1
    return response.status_code


def examples_phase(
    operation: Any, known: dict[str, list[Any]], tally: Tally
) -> set[tuple[str, int]]:
    """schemathesis' examples phase: every case it builds from the schema's examples
    (some combine a property's example with generated values). Returns the documented
    examples, (``"body"`` or the path parameter, index), sent in an accepted request."""
    name = f"{operation.method.upper()} {operation.path}"
    accepted: set[tuple[str, int]] = set()
    for strategy in operation.get_strategies_from_examples():
        case = find(strategy, lambda _: True, settings=HYPOTHESIS)
        status = _send(case, "examples", name, tally)
        given_values = {"body": case.body, **case.path_parameters}
        for key, values in known.items():
            if status == 200 and given_values.get(key) in values:
                accepted.add((key, values.index(given_values[key])))
    return accepted


def fuzz_phase(operation: Any, mode: GenerationMode, tally: Tally) -> None:
    name = f"{operation.method.upper()} {operation.path}"

    @given(case=operation.as_strategy(generation_mode=mode))
    @settings(HYPOTHESIS, max_examples=FUZZ.get(operation.path, FUZZ_DEFAULT))
    def fuzz(case: schemathesis.Case) -> None:
        _send(case, mode.value, name, tally)

    try:
        fuzz()
    except Unsatisfiable:
        # an operation without inputs (GET /healthz) has no invalid request
        assert mode is GenerationMode.NEGATIVE


def seeded_phase(
    operation: Any, bodies: list[Any], words: dict[str, set[str]], tally: Tally
) -> None:
    """Up to SEEDED requests, each body sent once."""
    name = f"{operation.method.upper()} {operation.path}"
    sent: set[str] = set()

    @given(body=seeded(bodies, words))
    @settings(HYPOTHESIS, max_examples=SEEDED[operation.path])
    def fuzz(body: Any) -> None:
        key = json.dumps(body, sort_keys=True)
        assume(key not in sent)
        sent.add(key)
        _send(operation.Case(body=body, media_type="application/json"), "seeded", name, tally)

    fuzz()


def _report(tally: Tally) -> str:
    lines = ["phase     operation                    requests  2xx   rate  statuses"]
    by: dict[tuple[str, str], Counter[int]] = {}
    for (phase, name, status), n in tally.items():
        by.setdefault((phase, name), Counter())[status] += n
    for (phase, name), statuses in sorted(by.items()):
        total, ok = statuses.total(), sum(n for s, n in statuses.items() if 200 <= s < 300)
        shown = dict(sorted(statuses.items()))
        lines.append(f"{phase:9s} {name:28s} {total:8d} {ok:4d} {ok / total:6.0%}  {shown}")
    for phase in sorted({p for p, _ in by}):
        total, ok = _count(tally, {phase})
        lines.append(f"{phase:9s} {'(all)':28s} {total:8d} {ok:4d} {ok / total:6.0%}")
    return "\n".join(lines)


def _count(tally: Tally, phases: set[str]) -> tuple[int, int]:
    """(requests, of them 2xx) in ``phases``."""
    chosen = [(status, n) for (phase, _, status), n in tally.items() if phase in phases]
    return sum(n for _, n in chosen), sum(n for s, n in chosen if 200 <= s < 300)


def test_generated_requests_reach_the_model_and_get_no_5xx() -> None:
    cpu = time.process_time()
    app: FastAPI = create_app(bounded_settings())
    spec = app.openapi()
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)
    tally: Tally = Counter()
    every = [result.ok() for result in schema.get_all_operations()]
    bodies = [b for op in every for b in documented(spec, op.path, op.method).get("body", [])]
    words = vocabulary(bodies)
    for operation in every:
        known = documented(spec, operation.path, operation.method)
        accepted = examples_phase(operation, known, tally)
        want = {(key, k) for key, values in known.items() for k in range(len(values))}
        assert accepted == want, f"{operation.path}: documented examples refused: {want - accepted}"
        for mode in GenerationMode:
            fuzz_phase(operation, mode, tally)
        if operation.path in SEEDED:
            seeded_phase(operation, known["body"], words, tally)
    cpu = time.process_time() - cpu
    print(f"\nschemathesis, {cpu:.0f} CPU s:\n{_report(tally)}")

    assert not [key for key in tally if key[2] >= 500]
    total, accepted = _count(tally, GENERATED)
    print(f"generated: {total} requests, {accepted} accepted ({accepted / total:.1%})")
    assert accepted >= MIN_ACCEPTED * total
    # the seeded requests reached the model through every operation that runs it
    for path in SEEDED:
        name = next(f"{op.method.upper()} {path}" for op in every if op.path == path)
        assert tally["seeded", name, 200] > 0, name
    assert cpu < MAX_CPU_S


@pytest.mark.parametrize(
    "body, changes, want",
    [
        ({"a": [1.0, 2.0, 3.0]}, {("a", 0): DROP, ("a", 2): DROP}, {"a": [2.0]}),
        ({"a": {"b": 1, "c": "on"}}, {("a", "b"): 2, ("a", "c"): DROP}, {"a": {"b": 2}}),
    ],
)
def test_changes_apply_to_a_copy(body: Any, changes: dict[Where, Any], want: Any) -> None:
    before = json.dumps(body)
    assert apply(body, changes) == want
    assert json.dumps(body) == before
