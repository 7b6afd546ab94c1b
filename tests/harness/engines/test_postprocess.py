"""Post-processed wear (harness/engines/postprocess.py, harness/engines/lammps/contacts.py): the
reference's wear laws and accounting fed with a run's per-contact records.

Held against independent things: LAMMPS' own run, post-processed, against the
reference's lammps dialect run with its wear (every bundled case whose wear does not
feed back); the closed forms of the bundled cases' ``[[expect]]`` entries (erosion of a
normal impact alpha_e u^2 rho d with u from free flight, a slide into rolling's
abrasion, the attrition cap); LAMMPS' per-atom forces and drifts for the records' pair
force and half-step velocities; laws written out here for hand-made records."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import BUNDLED, CASES, FEW_BODIES, approx, free_flight_contact, variant
from typer.testing import CliRunner

from attrition.cli import app
from harness.check.compare import check_case, shortened, tolerance
from harness.engines.lammps import contacts as lammps_contacts
from harness.engines.lammps.contacts import (
    ContactDumpError,
    contact_columns,
    contact_records,
    read_binary_dump,
)
from harness.engines.lammps.engine import LammpsEngine, run_case_lammps
from harness.engines.lammps.script import LammpsOptions, wall_fixes
from harness.engines.postprocess import (
    RECORD_COLUMNS,
    ContactRecords,
    NotPostProcessable,
    RecordError,
    WearSamples,
    not_post_processable,
    post_process,
    read_records,
    write_records,
)
from harness.engines.registry import production_engine
from refmodel.case.files import load_case, with_changes
from refmodel.case.model import Case
from refmodel.contact.kinematics import ParticleColumns
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case
from refmodel.study.closed_forms import evaluate

runner = CliRunner()
#: the outputs compared, per sample (R16: those the case's settings switch on)
WEAR = ("attrition", "attritionFlux", "attrition_erosive", "attrition_abrasive", "coating")
#: the bundled cases whose wear feeds back, or has no counterpart: never post-processed
NOT_POST_PROCESSED = {
    "species_mass_size": "changeParticleMass and changeParticleSize on",
    "heating_sliding": "heating_tangential_history on",
}
#: every one- and two-body case post-processed, and two assemblies (the others take 2-6
#: s each; `attrition check --engine lammps` runs them all)
POST_PROCESSED = [n for n in FEW_BODIES if n not in NOT_POST_PROCESSED] + [
    "newtons_cradle",
    "colliding_cloud",
]


def _text(output: str) -> str:
    return " ".join(output.split())


def _reference(case: Case) -> Result:
    return run_case(with_changes(case, contact={"dialect": "lammps"}))


def _reference_outputs(result: Result, k: int) -> dict[str, np.ndarray]:
    """The reference's outputs of sample ``k``, by name (refmodel.integrate.results.Result)."""
    s, p = result.samples, result.scene.particles
    return {
        "attrition": s.attrition[k],
        "attritionFlux": s.flux[k],
        "attrition_erosive": s.erosive[k],
        "attrition_abrasive": s.abrasive[k],
        "coating": np.maximum(p.coating0 - s.attrition[k], 0.0),
    }


def _worst(wear: WearSamples, result: Result) -> dict[str, float]:
    """Per output: the largest |post-processed - reference| over samples and particles,
    relative to the reference's largest |value| over the run (tiny floor: an output that
    stays zero must be zero)."""
    assert wear.step == result.samples.step
    worst = {}
    for name in WEAR:
        if name not in wear.outputs(0):
            continue
        ref = np.array([_reference_outputs(result, k)[name] for k in range(len(wear.step))])
        got = np.array([wear.outputs(k)[name] for k in range(len(wear.step))])
        worst[name] = float(np.max(np.abs(got - ref))) / max(float(np.max(np.abs(ref))), 1e-300)
    return worst


@pytest.mark.lammps
@pytest.mark.parametrize("name", POST_PROCESSED)
def test_post_processed_lammps_wear_is_the_lammps_dialects(
    lammps: str, tmp_path: Path, name: str
) -> None:
    """LAMMPS' run, its contacts post-processed: attrition, its flux, its erosive and
    abrasive parts (and the coating) at every sample within 1e-9 of their scale of the
    reference's lammps dialect run with the case's wear (1e-6 for an assembly, whose
    mechanics part at round-off: docs/harness.md); and the case's closed forms of its
    wear (its ``[[expect]]`` entries) hold for it within their tolerances."""
    case, _ = shortened(load_case(CASES / f"{name}.toml"))
    assert not_post_processable(case) is None
    run = LammpsEngine().run(lammps, case, tmp_path)
    assert run.wear is not None and run.post_processed is not None
    assert not (tmp_path / "dump.contacts.bin").exists()  # read, then deleted
    result = _reference(case)
    worst = _worst(run.wear, result)
    assert {"attrition", "attritionFlux"} <= set(worst)
    bound = tolerance(case, "attrition")
    assert bound == (1e-9 if len(case.bodies) <= 2 else 1e-6)
    assert max(worst.values()) <= bound, worst
    final = run.wear.outputs(len(run.wear.step) - 1)
    if np.any(result.attrition > 0):  # something was compared
        assert np.any(final["attrition"] > 0)
    for e in case.expect:
        if e.quantity in WEAR and e.closed_form is not None:
            k = case.body_ids.index(e.particle)
            expected = evaluate(e.closed_form, case, e.quantity, k)
            got = float(final[e.quantity][k])
            assert abs(got - expected) <= e.allowed(expected), (e.quantity, e.closed_form)


@pytest.mark.lammps
def test_a_head_on_impact_erodes_each_sphere_by_ghadiri_zhang(lammps: str, tmp_path: Path) -> None:
    """Two spheres of other sizes and densities meet head-on: each erodes once, by
    alpha_e u^2 rho d with its own rho and d, u the approach speed at the first step in
    contact, from free flight (tests/conftest.py); nothing abrades (no slip)."""
    case = load_case(CASES / "headon_pp_damped.toml")
    touch = free_flight_contact(case)
    alpha = case.interactions["1-1"].erosive_wear_severity
    assert alpha is not None
    run = LammpsEngine().run(lammps, case, tmp_path)
    assert run.wear is not None
    final = run.wear.outputs(len(run.wear.step) - 1)
    for k, body in enumerate(case.bodies):
        expected = alpha * touch.u**2 * body.density * body.diameter
        assert final["attrition_erosive"][k] == approx(expected, rel=1e-12)
    assert final["attrition_erosive"][0] != approx(final["attrition_erosive"][1], rel=1e-3)
    assert np.all(final["attrition_abrasive"] <= 1e-15 * final["attrition_erosive"])


def _records(lammps: str, case: Case, folder: Path) -> tuple[ContactRecords, Any]:
    run_case_lammps(lammps, case, folder, LammpsOptions(contacts=True))
    dump = folder / "dump.contacts.bin"
    return contact_records(case, dump, list(wall_fixes(case))), read_binary_dump(dump)


@pytest.mark.lammps
def test_the_records_are_what_the_force_saw(lammps: str, tmp_path: Path) -> None:
    """An oblique pair without gravity: each sphere's only force is the pair's, so LAMMPS'
    per-atom force along n is the pair's normal force (up to the shear's part along n,
    which LAMMPS leaves below 1e-10 of the Coulomb bound): the recomputed Fn equals it to
    1e-9 of its peak. And the half-step velocities rebuilt from the end-of-step ones are
    the drifts (x_s - x_{s-1}) / dt of fix nve/sphere's position update."""
    case = load_case(CASES / "oblique_pp_30.toml")
    records, dump = _records(lammps, case, tmp_path)
    assert np.all(records.wall < 0) and len(records) > 10
    s = records.step
    x, f = dump.data[:, :, 1:4], dump.data[:, :, 10:13]
    d = x[s, 0] - x[s, 1]
    n = d / np.linalg.norm(d, axis=1)[:, None]
    own = np.einsum("ck,ck->c", f[s, 0], n)
    assert np.max(np.abs(records.fn - own)) <= 1e-9 * np.max(np.abs(own))
    # vn from the drifts: (v_half_i - v_half_j).n
    dt = case.simulation.timestep
    drift = (x[s] - x[s - 1]) / dt
    vn = np.einsum("ck,ck->c", drift[:, 0] - drift[:, 1], n)
    assert np.max(np.abs(records.vn - vn)) <= 1e-9 * np.max(np.abs(vn))
    # at the first step in contact |vn| is the approach speed of free flight
    assert abs(records.vn[0]) == approx(free_flight_contact(case).u, rel=1e-12)


@pytest.mark.lammps
def test_the_end_of_step_velocities_fail_the_check_and_name_the_wear(
    lammps: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The trap of docs/model.md: records with the velocities LAMMPS dumps (the end of the
    step) instead of the half-step ones its force saw. The check catches it, naming the
    abrasion (the slip of an oblique impact), while the mechanics still pass."""
    case = load_case(CASES / "oblique_pw_45.toml")

    def end_of_step(scene: Any, d: np.ndarray) -> ParticleColumns:
        flat = len(d) * d.shape[1]
        x, v, w = (d[:, :, k : k + 3].reshape(flat, 3) for k in (1, 4, 7))
        return ParticleColumns.of(x, v, w, d[:, :, 16].ravel(), d[:, :, 17].ravel())

    monkeypatch.setattr(lammps_contacts, "_half_step", end_of_step)
    report = check_case(case, production_engine("lammps"), lammps, tmp_path)
    failed = {q.name for q in report.quantities if not q.passed}
    assert "attrition_abrasive" in failed and not failed & {"x", "v", "omega"}
    assert report.failure_message().startswith(("attrition", "attritionFlux"))


def test_a_case_whose_wear_feeds_back_is_not_post_processed() -> None:
    """changeParticleMass and changeParticleSize make the mechanics follow the wear, which
    a code without wear did not do; heating has no counterpart. Coating and species alone
    only bound the wear (refmodel.wear.accounting): those are post-processed, and so is a
    feedback setting whose stage simulation.effects leaves out."""
    for name, why in NOT_POST_PROCESSED.items():
        case = load_case(CASES / f"{name}.toml")
        reason = not_post_processable(case)
        assert reason is not None and reason.startswith(why), reason
        assert LammpsEngine().mechanics_only_reason(case) == (
            f"LAMMPS has no attrition model, and the wear is not post-processed: {reason}"
        )
        with pytest.raises(NotPostProcessable, match=why):
            post_process(case, ContactRecords.empty())
    assert "feeds back into the mechanics" in str(
        not_post_processable(load_case(CASES / "species_mass_size.toml"))
    )
    species_only = variant("species_mass_size", **{"simulation.effects": ["abrasion", "species"]})
    assert not_post_processable(species_only) is None
    for name in BUNDLED:
        if name not in NOT_POST_PROCESSED:
            assert not_post_processable(load_case(CASES / f"{name}.toml")) is None, name
    no_wear = variant("oblique_pp_30", **{"contact.tangential": "history", "contact.settings": {}})
    assert "no wear to post-process" in str(not_post_processable(no_wear))


def test_the_command_refuses_a_case_whose_wear_feeds_back(tmp_path: Path) -> None:
    path = tmp_path / "contacts.csv"
    path.write_text(",".join(RECORD_COLUMNS) + "\n")
    result = runner.invoke(app, ["postprocess", str(CASES / "species_mass_size.toml"), str(path)])
    assert result.exit_code == 2
    assert "the wear feeds back into the mechanics" in _text(result.output)


@pytest.mark.lammps
def test_the_check_of_a_case_with_feedback_names_the_reason(lammps: str, tmp_path: Path) -> None:
    """`attrition check --engine lammps`: the wear of slide_to_roll post-processed and
    compared (the report says so), species_mass_size's mechanics only, with the reason."""
    report = tmp_path / "report"
    result = runner.invoke(
        app,
        [
            "check",
            str(CASES / "slide_to_roll.toml"),
            str(CASES / "species_mass_size.toml"),
            "--engine",
            "lammps",
            "--binary",
            lammps,
            "--report",
            str(report),
        ],
    )
    assert result.exit_code == 0, result.output
    done = {r["case"]: r for r in json.loads((report / "report.json").read_text())["reports"]}
    post, fed = done["slide_to_roll"], done["species_mass_size"]
    assert post["passed"] and post["mechanics_only"] is None
    assert post["post_processed"].startswith("wear post-processed")
    assert {"attrition", "attrition_abrasive"} <= {q["name"] for q in post["quantities"]}
    assert fed["passed"] and fed["post_processed"] is None
    assert "changeParticleMass and changeParticleSize on" in fed["mechanics_only"]
    assert {q["name"] for q in fed["quantities"]} == {"x", "v", "omega"}
    md = (report / "report.md").read_text()
    assert "wear post-processed from the contacts of every step" in md
    assert "the wear feeds back into the mechanics" in _text(md)
    assert "wear post-processed" in _text(result.output)


# --- Hand-made records: the laws written out here -------------------------------------


def _rows(*rows: tuple[int, int, int, int, float, float, float, float, float]) -> str:
    return ",".join(RECORD_COLUMNS) + "\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows)


def test_hand_made_records_wear_by_the_laws(tmp_path: Path) -> None:
    """A sphere and a wall (normal_pw's): a contact from step 1 to 3, apart at 4, again at
    5 (a new impact). Erosion alpha_e u^2 rho d at steps 1 and 5 with that step's |vn|
    (a record at step 0, the set-up, counts nothing), abrasion alpha_a |Fn| |vt| dt every
    step in contact; the samples are the reference's steps."""
    case = with_changes(
        load_case(CASES / "normal_pw.toml"), simulation={"duration": 10 * 5e-7, "output_every": 2}
    )
    body = case.bodies[0]
    inter = case.interaction(body.type, case.walls[0].type)
    a_e, a_a = inter.erosive_wear_severity, inter.abrasive_wear_severity
    assert a_e and a_a
    dt = case.simulation.timestep
    path = tmp_path / "contacts.csv"
    path.write_text(
        _rows(
            (0, 1, 0, 1, 9.0, -9.0, 9.0, 0.0, 0.0),
            (1, 1, 0, 1, 2.0, -1.5, 0.3, 0.4, 0.0),
            (2, 1, 0, 1, 5.0, -0.5, 0.0, 0.0, 0.0),
            (3, 1, 0, 1, -1.0, 0.25, 0.0, 0.0, 1.2),
            (5, 1, 0, 1, 4.0, -2.0, 0.6, 0.0, 0.8),
        )
    )
    wear = post_process(case, read_records(path, case))
    assert wear.step == [0, 2, 4, 6, 8, 10]
    rho_d = body.density * body.diameter
    erosive = a_e * (1.5**2 + 2.0**2) * rho_d
    abrasive = a_a * dt * (2.0 * 0.5 + 5.0 * 0.0 + 1.0 * 1.2 + 4.0 * 1.0)
    final = wear.outputs(5)
    assert final["attrition_erosive"][0] == approx(erosive, rel=1e-15)
    assert final["attrition_abrasive"][0] == approx(abrasive, rel=1e-15)
    assert final["attrition"][0] == approx(erosive + abrasive, rel=1e-15)
    at_2 = wear.outputs(1)
    assert at_2["attrition_erosive"][0] == approx(a_e * 1.5**2 * rho_d, rel=1e-15)
    assert at_2["attritionFlux"][0] == 0.0  # step 2: no slip, no new impact
    assert wear.outputs(0)["attrition"][0] == 0.0
    assert wear.outputs(2)["attritionFlux"][0] == 0.0  # step 4: apart


def test_the_limits_and_the_cap_apply_to_records(tmp_path: Path) -> None:
    """useVelocityLimit: an impact at u_0 exactly does not erode, one faster does (R4);
    useAttritionLimit: the total lands on the cap and stays there (R6)."""
    data = variant(
        "velocity_limit_above", **{"simulation.duration": 4 * 5e-7, "simulation.output_every": 1}
    )
    inter = data.interaction(data.bodies[0].type, data.walls[0].type)
    u0 = inter.velocity_limit
    assert u0
    path = tmp_path / "contacts.csv"
    path.write_text(
        _rows((1, 1, 0, 1, 1.0, -u0, 0.0, 0.0, 0.0), (3, 1, 0, 1, 1.0, -2 * u0, 0.0, 0.0, 0.0))
    )
    wear = post_process(data, read_records(path, data))
    assert wear.outputs(1)["attrition_erosive"][0] == 0.0
    rho_d = data.bodies[0].density * data.bodies[0].diameter
    assert wear.outputs(3)["attrition_erosive"][0] == approx(
        inter.erosive_wear_severity * (2 * u0) ** 2 * rho_d, rel=1e-15
    )
    capped = variant("attrition_limit_reached", **{"simulation.duration": 3e-5})
    cap = capped.material(capped.bodies[0].type).attrition_limit
    assert cap
    steps = capped.simulation.steps
    rows = [(s, 1, 0, 1, 1.0, 0.0, 1e9, 0.0, 0.0) for s in range(1, steps + 1)]  # abrades hard
    path.write_text(_rows(*rows))
    wear = post_process(capped, read_records(path, capped))
    assert wear.attrition[-1][0] == cap  # exactly on it
    assert wear.attrition[1][0] == cap and wear.flux[-1][0] == 0.0


@pytest.mark.lammps
def test_a_record_file_gives_the_same_wear_and_the_command_writes_it(
    lammps: str, tmp_path: Path
) -> None:
    """LAMMPS' records of oblique_pp_30 written as a record file and read back give the
    same wear bit for bit; `attrition postprocess CASE FILE --out` writes its samples."""
    case = load_case(CASES / "oblique_pp_30.toml")
    records, _ = _records(lammps, case, tmp_path / "run")
    path = tmp_path / "contacts.csv"
    write_records(path, records)
    direct, again = post_process(case, records), post_process(case, read_records(path, case))
    for k in range(len(direct.step)):
        for name, values in direct.outputs(k).items():
            assert np.array_equal(values, again.outputs(k)[name]), name
    out = tmp_path / "samples.csv"
    result = runner.invoke(
        app, ["postprocess", str(CASES / "oblique_pp_30.toml"), str(path), "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    lines = out.read_text().splitlines()
    assert lines[0] == "step,id,attrition,attritionFlux,attrition_erosive,attrition_abrasive"
    last = {int(r.split(",")[1]): float(r.split(",")[2]) for r in lines[-2:]}
    reference = _reference(case).attrition
    assert last == {1: approx(reference[0], rel=1e-9), 2: approx(reference[1], rel=1e-9)}


# --- Malformed records ------------------------------------------------------------------

HEADER = ",".join(RECORD_COLUMNS)
GOOD = "1,1,2,0,1.0,-1.0,0.0,0.0,0.0"
MALFORMED = {
    "empty": ("", "contacts.csv is empty: no header row"),
    "unknown column": (
        HEADER + ",foo\n" + GOOD + ",1\n",
        "contacts.csv: unknown column 'foo' (the columns: step, i, j, wall, fn, vn, vtx",
    ),
    "missing column": (HEADER.replace(",vtz", "") + "\n", "contacts.csv: no column vtz"),
    "column twice": (HEADER + ",fn\n", "contacts.csv: column 'fn' twice in the header"),
    "short row": (HEADER + "\n1,1,2,0,1.0\n", "contacts.csv line 2: 5 fields, the header has 9"),
    "not an integer": (
        HEADER + "\n1.5,1,2,0,1.0,-1.0,0,0,0\n",
        "contacts.csv line 2, column step: '1.5' is not an integer",
    ),
    "not a number": (
        HEADER + "\n" + GOOD + "\n2,1,2,0,abc,-1.0,0,0,0\n",
        "contacts.csv line 3, column fn: 'abc' is not a number",
    ),
    "not finite": (
        HEADER + "\n1,1,2,0,1.0,nan,0,0,0\n",
        "contacts.csv line 2, column vn: nan is not finite",
    ),
    "no such body": (
        HEADER + "\n1,3,2,0,1.0,-1.0,0,0,0\n",
        "contacts.csv line 2: i 3 is not one of the bodies 1..2",
    ),
    "body 0": (HEADER + "\n1,0,2,0,1.0,-1.0,0,0,0\n", "i 0 is not a body number (from 1)"),
    "both partners": (
        HEADER + "\n1,1,2,1,1.0,-1.0,0,0,0\n",
        "contacts.csv line 2: one of j and wall names the partner, the other is 0",
    ),
    "no partner": (HEADER + "\n1,1,0,0,1.0,-1.0,0,0,0\n", "one of j and wall names the partner"),
    "itself": (HEADER + "\n1,2,2,0,1.0,-1.0,0,0,0\n", "j 2 is not one of the bodies 1..2 other"),
    "no such wall": (
        HEADER + "\n1,1,0,1,1.0,-1.0,0,0,0\n",
        "contacts.csv line 2: wall 1 is not a wall: the case has none",
    ),
    "step beyond": (
        HEADER + "\n3001,1,2,0,1.0,-1.0,0,0,0\n",
        "contacts.csv line 2: step 3001 is not one of 0..3000",
    ),
    "out of order": (
        HEADER + "\n2,1,2,0,1.0,-1.0,0,0,0\n1,1,2,0,1.0,-1.0,0,0,0\n",
        "contacts.csv line 3: step 1 after step 2: not ordered by step",
    ),
    "twice a step": (
        HEADER + "\n" + GOOD + "\n1,2,1,0,1.0,-1.0,0,0,0\n",
        "contacts.csv line 3: the same contact again at step 1 (first on line 2)",
    ),
}


@pytest.mark.parametrize("defect", MALFORMED)
def test_a_malformed_record_file_is_refused_with_what_is_wrong(tmp_path: Path, defect: str) -> None:
    text, message = MALFORMED[defect]
    path = tmp_path / "contacts.csv"
    path.write_text(text)
    case = load_case(CASES / "oblique_pp_30.toml")
    with pytest.raises(RecordError) as err:
        read_records(path, case)
    assert message in str(err.value)
    result = runner.invoke(app, ["postprocess", str(CASES / "oblique_pp_30.toml"), str(path)])
    assert result.exit_code == 2
    assert message in _text(result.output) and "Traceback" not in result.output


def _frame(step: int, columns: str, rows: np.ndarray) -> bytes:
    """One frame of a binary dump custom as LAMMPS 20220106 writes it (dump_custom.cpp
    header_binary, write_binary: one rank)."""

    def packed(dtype: str) -> Any:
        return lambda *v: np.array(v, dtype=dtype).tobytes()

    i4, i8, f8 = packed("<i4"), packed("<i8"), packed("<f8")
    head = i8(-10) + b"DUMPCUSTOM" + i4(1, 2) + i8(step, len(rows)) + i4(0) + i4(*[1] * 6)
    head += f8(*[-1.0, 1.0] * 3) + i4(rows.shape[1]) + i4(0) + b"\0"
    head += i4(len(columns)) + columns.encode("ascii") + i4(1)
    return head + i4(rows.size) + f8(*rows.ravel())


def test_a_contacts_dump_that_is_not_the_runs_is_refused(tmp_path: Path) -> None:
    """The LAMMPS adapter reads only the binary dump the writer asked for, of every step."""
    case = load_case(CASES / "oblique_pp_30.toml")
    fixes = list(wall_fixes(case))
    dump = tmp_path / "dump.contacts.bin"
    dump.write_bytes(b"ITEM: TIMESTEP\n0\n")
    with pytest.raises(ContactDumpError, match="frame 1 is no binary dump custom"):
        read_binary_dump(dump)
    columns = " ".join(contact_columns(case, fixes))
    state = np.zeros((2, len(columns.split())))
    state[:, 0] = [1, 2]
    whole = b"".join(_frame(s, columns, state) for s in range(case.simulation.steps + 1))
    dump.write_bytes(whole[:-8])
    with pytest.raises(ContactDumpError, match="ends inside frame 3001"):
        read_binary_dump(dump)
    dump.write_bytes(b"".join(_frame(s, columns, state) for s in (0, 1, 2)))
    with pytest.raises(ContactDumpError, match=r"steps 0\.\.2 \(3\), not every step 0\.\.3000"):
        contact_records(case, dump, fixes)
    dump.write_bytes(_frame(0, "id x y z", state[:, :4]))
    with pytest.raises(ContactDumpError, match="columns id x y z, not id x y z vx"):
        contact_records(case, dump, fixes)


def test_the_check_compares_with_the_reference_wearing() -> None:
    """The check's reference is the lammps dialect with the case's wear on."""
    case = load_case(CASES / "oblique_pp_30.toml")
    ref = LammpsEngine().reference_case(case)
    assert ref.contact.dialect == "lammps" and ref.contact.tangential_model.wears
