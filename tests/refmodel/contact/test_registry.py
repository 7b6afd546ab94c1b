"""The contact-model registry: a sub-model added from outside the package runs in the
stepper, the validator and the pipeline without changes to them, and no code outside the
registry chooses a model by comparing its name."""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from conftest import ROOT, variant

from refmodel.case.errors import CaseError
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.scene import build_scene
from refmodel.contact import registry
from refmodel.contact.base import NormalForce, TangentialForce, TangentialModel
from refmodel.contact.kinematics import Kinematics
from refmodel.integrate.converged import UnsupportedCase, converged
from refmodel.integrate.runner import run_case
from refmodel.integrate.stepper import Stepper

Array = np.ndarray


class Frictionless(TangentialModel):
    """A toy: no tangential force at all; it counts each contact's steps in a slot of its
    own, to show that slots are allocated, handed to it and kept."""

    name = "frictionless"
    slots: ClassVar[Mapping[str, tuple[int | None, type]]] = {"steps": (None, np.int64)}
    mechanics = "frictionless"

    def force(
        self,
        kin: Kinematics,
        cn: NormalForce,
        slots: Mapping[str, Array],
        mu: Array,
        dt: float,
        update_history: bool,
        heating: bool,
        slip: Array,
    ) -> TangentialForce:
        if update_history:
            slots["steps"] += 1
        return TangentialForce(ft=np.zeros_like(kin.vtr), p_diss=np.zeros(len(cn.fn)))


@pytest.fixture
def toy() -> Iterator[TangentialModel]:
    model = Frictionless()
    registry.register(model)
    try:
        yield model
    finally:
        registry.unregister(model)


def _oblique(tangential: str, **changes: object) -> object:
    return variant(
        "oblique_pw_45", **{"contact.tangential": tangential, "contact.settings": {}, **changes}
    )


@pytest.mark.usefixtures("toy")
def test_a_toy_tangential_model_runs_a_case() -> None:
    """Without a tangential force an oblique impact on a wall keeps its tangential
    velocity and gets no spin, bit for bit, and its normal motion is that of the same
    impact without tangential velocity (the wall's normal is an axis: v_n is v_z)."""
    case = _oblique("frictionless")
    v0 = np.array(case.bodies[0].velocity)
    result = run_case(case)
    p = result.scene.particles
    assert np.array_equal(p.v[0, :2], v0[:2])
    assert not np.any(p.omega)
    assert result.attrition.tolist() == [0.0]  # a model that does not wear: no wear stage
    head_on = run_case(_oblique("frictionless", **{"particles[0].velocity": [0.0, 0.0, v0[2]]}))
    assert np.array_equal(result.samples.v[-1][:, 2], head_on.samples.v[-1][:, 2])
    assert p.v[0, 2] > 0.0  # it rebounded


@pytest.mark.usefixtures("toy")
def test_the_toy_models_slots_are_kept_per_contact() -> None:
    case = _oblique("frictionless")
    scene = build_scene(case)
    stepper = Stepper(scene, compile_pipeline(case), diagnostics=True)
    stepper.setup()
    for _ in range(scene.steps):
        stepper.advance()
    walls = stepper.wall_candidates.history
    # a wall contact's history is cleared once it stops touching (LIGGGHTS): so the count
    # is back to 0 after the rebound, while the diagnostics counted the steps in contact
    assert walls["steps"].tolist() == [0]
    assert walls["contact_steps"][0] > 10


@pytest.mark.usefixtures("toy")
def test_the_validator_and_the_pipeline_ask_the_model() -> None:
    case = _oblique("frictionless")
    why = {s.name: s.reason for s in compile_pipeline(case).stages}
    assert why["erosion"] == "tangential frictionless has no wear"
    with pytest.raises(
        CaseError,
        match="contact.settings.useForceLimit: applies only to "
        "tangential 'history/attrition', not 'frictionless'",
    ):
        _oblique("frictionless", **{"contact.settings": {"useForceLimit": "on"}})
    with pytest.raises(UnsupportedCase, match="contact.tangential: the converged mode"):
        converged(case)


def test_an_unregistered_model_is_refused_by_name() -> None:
    with pytest.raises(
        CaseError, match="contact.tangential: .*no tangential model 'frictionless'; the models are"
    ):
        _oblique("frictionless")


#: where model names may be compared: the registry and the sub-models themselves, and
#: the LAMMPS writer's table of LAMMPS' keywords for each of them
ALLOWED = ("refmodel/contact/", "harness/engines/lammps/coefficients.py")


def _model_name_comparisons(path: Path) -> Iterator[tuple[int, str]]:
    names = set(registry.NORMAL) | set(registry.TANGENTIAL)

    def literals(node: ast.AST) -> set[str]:
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            return {node.value}
        if isinstance(node, ast.Tuple | ast.List | ast.Set):
            return set().union(*(literals(e) for e in node.elts))
        return set()

    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Compare):
            used = set().union(*(literals(n) for n in (node.left, *node.comparators)))
            if used & names:
                yield node.lineno, ", ".join(sorted(used & names))
        elif isinstance(node, ast.Dict):  # a lookup table keyed by model names
            keys = set().union(*(literals(k) for k in node.keys if k is not None))
            if len(keys & names) > 1:
                yield node.lineno, ", ".join(sorted(keys & names))


def test_no_code_outside_the_registry_compares_model_names() -> None:
    found = []
    for package in ("refmodel", "harness", "service", "bench"):
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel.startswith(ALLOWED):
                continue
            found += [f"{rel}:{line}: {what}" for line, what in _model_name_comparisons(path)]
    assert not found, "model names compared outside the registry:\n" + "\n".join(found)
