"""A particle's own ``id`` (``particles[K].id``) survives every engine: the reference's
outputs, LIGGGHTS' and LAMMPS' data files and dumps (the atoms numbered with the case's
ids), the exec protocol's samples.csv (protocol 2); the comparison pairs the particles
by id, never by the order an engine writes them in; an id an engine cannot take is
refused, naming the field (docs/harness.md, "Atom ids").

The cases give ids 7 then 3: listed in another order than their ids, so that pairing
by position in a sorted list, or numbering the atoms 1..N, swaps the two particles,
which differ in speed (and, in coating_moisture, in liquid and position)."""

from __future__ import annotations

import csv
import json
import shlex
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import variant

from harness.check.compare import CaseReport, check_case
from harness.engines.dumps import Frame, read_dump_custom
from harness.engines.exec_engine import SAMPLES_FILE
from harness.engines.liggghts.engine import LIGGGHTS, LIGGGHTS_ATTRITION
from harness.engines.liggghts.script import write_data, write_script
from harness.engines.registry import production_engine
from refmodel.case.model import Case
from refmodel.integrate.output import summary, timeseries_rows
from refmodel.integrate.runner import run_case

IDS = (7, 3)
PROGRAMS = Path(__file__).resolve().parent / "programs"
ROOT = Path(__file__).resolve().parents[3]


def _with_ids(name: str, ids: tuple[int, ...] = IDS, steps: int | None = None) -> Case:
    changes: dict[str, object] = {f"particles[{k}].id": i for k, i in enumerate(ids)}
    case = variant(name, **changes)
    if steps is not None:
        case = variant(name, **changes, **{"simulation.duration": steps * case.simulation.timestep})
    return case


PAIR = "oblique_pp_30"  # wear, erosive and abrasive; particle 7 moves, 3 is at rest
COATED = "coating_moisture"  # per-particle coating and liquid: `set atom ID` lines


def _check(engine: str, case: Case, binary: str | None, tmp_path: Path) -> CaseReport:
    chosen = production_engine(engine)
    found = binary or chosen.find() or ""
    return check_case(case, chosen, found, tmp_path / "run")


def _dumped_ids(run: Path) -> list[list[int]]:
    """The atom ids of every frame of the run folder's dump.atoms, in file order."""
    frames = read_dump_custom(run / "dump.atoms")
    return [f.columns["id"].astype(int).tolist() for f in frames]


def _exec(tmp_path: Path, script: Path, *args: str, env: str = "") -> str:
    """``exec:`` and a wrapper running ``script args`` with this interpreter."""
    wrapper = tmp_path / "-".join((script.stem, *args))
    command = " ".join(shlex.quote(a) for a in (sys.executable, str(script), *args))
    wrapper.write_text(
        f"#!/bin/sh\nexport PYTHONPATH={shlex.quote(str(ROOT))}${{PYTHONPATH:+:$PYTHONPATH}}\n"
        f'{env}exec {command} "$@"\n'
    )
    wrapper.chmod(0o755)
    return f"exec:{wrapper}"


def _passes_with_ids(report: CaseReport) -> None:
    assert report.passed, report.failure_message()
    assert report.series is not None  # the plot names the particle by its id
    assert report.series.label.split("particle ")[1].split()[0] in {"7", "3"}
    # a pair compared bit for bit; swapped particles would differ by their whole speed
    assert all(q.max_rel <= 1e-9 for q in report.quantities), report.quantities


# -- the reference ------------------------------------------------------------------------


def test_the_reference_keeps_the_ids_in_body_order() -> None:
    result = run_case(_with_ids(PAIR))
    assert [p["id"] for p in summary(result)["particles"]] == list(IDS)
    header, rows = timeseries_rows(result)
    k = header.index("id")
    assert [int(r[k]) for r in rows[:2]] == list(IDS)
    # the moving sphere keeps its id: 7 starts at 1.73 m/s, 3 at rest
    first = summary(run_case(_with_ids(PAIR, steps=1)))["particles"]
    assert first[0]["velocity"][0] > 1.7 and first[1]["velocity"][0] < 1e-3


# -- the script writer ----------------------------------------------------------------------


def test_the_data_file_numbers_the_atoms_with_the_case_ids() -> None:
    case = _with_ids(COATED)
    data = write_data(case).splitlines()
    atoms = data[data.index("Atoms") + 2 : data.index("Atoms") + 4]
    velocities = data[data.index("Velocities") + 2 :]
    assert [int(line.split()[0]) for line in atoms] == list(IDS)
    assert [int(line.split()[0]) for line in velocities] == list(IDS)
    script = write_script(case)
    assert "atom_modify map hash" in script  # an array as long as the largest id otherwise
    # the wet sphere is the second listed, id 3: its liquid is set on atom 3
    assert "set atom 3 property/atom surfaceLiquidContent 0.2" in script
    assert "set atom 2 " not in script
    plain = variant(COATED, **{"simulation.output_every": 20})
    assert "atom_modify map array" in write_script(plain)  # no ids: as before


def test_a_frame_is_paired_by_id_whatever_its_row_order() -> None:
    frame = Frame(5, {"id": np.array([3.0, 7.0]), "vx": np.array([0.0, 1.7])})
    ordered = frame.in_body_order(IDS)
    assert ordered.columns["id"].tolist() == [7.0, 3.0]
    assert ordered.columns["vx"].tolist() == [1.7, 0.0]
    for wrong in ((7, 4), (7,), (7, 3, 1)):
        with pytest.raises(ValueError, match="the atoms are ids 3, 7, not the case's"):
            frame.in_body_order(wrong)


# -- LIGGGHTS ---------------------------------------------------------------------------------


@pytest.mark.liggghts
@pytest.mark.parametrize(("name", "steps"), [(PAIR, None), (COATED, 2000)])
def test_the_addon_runs_the_case_ids(
    name: str, steps: int | None, liggghts_attrition: str, tmp_path: Path
) -> None:
    case = _with_ids(name, steps=steps)
    report = _check(LIGGGHTS_ATTRITION, case, liggghts_attrition, tmp_path)
    _passes_with_ids(report)
    assert report.mechanics_only is None and "attrition" in {q.name for q in report.quantities}
    assert all(sorted(ids) == sorted(IDS) for ids in _dumped_ids(tmp_path / "run"))
    if name == COATED:  # the dry sphere (7) wears, the wet one (3, `set atom 3`) does not
        last = read_dump_custom(tmp_path / "run" / "dump.atoms")[-1].columns
        worn = dict(zip(last["id"].astype(int).tolist(), last["f_attrition"].tolist(), strict=True))
        assert worn[7] > 1e-4 and worn[3] == 0.0, worn


@pytest.mark.liggghts
def test_stock_liggghts_runs_the_case_ids(liggghts: str, tmp_path: Path) -> None:
    report = _check(LIGGGHTS, _with_ids(PAIR), liggghts, tmp_path)
    _passes_with_ids(report)
    assert all(sorted(ids) == sorted(IDS) for ids in _dumped_ids(tmp_path / "run"))


@pytest.mark.liggghts
def test_the_largest_32_bit_id_runs_and_one_above_is_refused(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    largest = 2**31 - 1  # LIGGGHTS' tagint is a 32-bit int; a hash map holds it
    report = _check(LIGGGHTS_ATTRITION, _with_ids(PAIR, (largest, 3)), None, tmp_path)
    assert report.passed, report.failure_message()
    assert _dumped_ids(tmp_path / "run")[0] == [3, largest]  # sorted by id
    refused = _check(LIGGGHTS_ATTRITION, _with_ids(PAIR, (largest + 1, 3)), None, tmp_path)
    assert refused.not_runnable == (
        f"particles[0].id = {largest + 1} is above LIGGGHTS' largest atom id {largest}"
    )
    assert not refused.failed and not refused.quantities


# -- LAMMPS -----------------------------------------------------------------------------------


@pytest.mark.lammps
def test_lammps_runs_the_case_ids_and_post_processes_their_wear(
    lammps: str, tmp_path: Path
) -> None:
    report = _check("lammps", _with_ids(PAIR), lammps, tmp_path)
    _passes_with_ids(report)
    assert report.post_processed is not None  # the contacts dump read in body order
    assert {"attrition", "attrition_erosive"} <= {q.name for q in report.quantities}
    assert all(ids == sorted(IDS) for ids in _dumped_ids(tmp_path / "run"))  # sort id


@pytest.mark.lammps
def test_lammps_refuses_an_id_it_cannot_read(lammps: str, tmp_path: Path) -> None:
    # an id of 2147483647 stops LAMMPS' read_data: "One or more atom IDs is too big"
    report = _check("lammps", _with_ids(PAIR, (2**31 - 1, 3)), lammps, tmp_path)
    assert report.not_runnable == (
        "particles[0].id = 2147483647 is above LAMMPS' largest atom id 2147483646"
    )


# -- the exec protocol ----------------------------------------------------------------------


def _sample_ids(run: Path) -> list[int]:
    with (run / SAMPLES_FILE).open() as f:
        return [int(row["id"]) for row in csv.DictReader(f)]


def test_the_example_engine_writes_the_case_ids(tmp_path: Path) -> None:
    report = _check(
        _exec(tmp_path, PROGRAMS / "reference_engine.py"), _with_ids(PAIR), None, tmp_path
    )
    _passes_with_ids(report)
    assert all(q.max_abs == 0.0 for q in report.quantities)  # the reference itself
    assert _sample_ids(tmp_path / "run")[:2] == list(IDS)  # protocol 2: the atom ids
    sent = json.loads((tmp_path / "run" / "case.json").read_text())["case"]
    assert [p["id"] for p in sent["particles"]] == list(IDS)


def test_a_protocol_1_engine_numbers_by_position_and_is_mapped(tmp_path: Path) -> None:
    engine = _exec(tmp_path, PROGRAMS / "reference_engine.py", "--protocol", "1")
    report = _check(engine, _with_ids(PAIR), None, tmp_path)
    _passes_with_ids(report)
    assert _sample_ids(tmp_path / "run")[:2] == [1, 2]


@pytest.mark.parametrize(
    ("defect", "passes"),
    [
        ("reverse-rows", True),  # rows in any order: paired by id
        ("swap-ids", False),  # 7's values under 3's id: the comparison sees it
    ],
)
def test_rows_are_paired_by_id(defect: str, passes: bool, tmp_path: Path) -> None:
    engine = _exec(tmp_path, PROGRAMS / "broken_engine.py", defect)
    report = _check(engine, _with_ids(PAIR), None, tmp_path)
    assert report.passed is passes, report.failure_message()
    if not passes:
        assert report.failure_message().startswith("x: relative error"), report.failure_message()


def test_positions_for_ids_in_protocol_2_are_an_error(tmp_path: Path) -> None:
    engine = _exec(tmp_path, PROGRAMS / "broken_engine.py", "positions-as-ids")
    report = _check(engine, _with_ids(PAIR), None, tmp_path)
    assert report.failed
    assert report.error == f"{engine}: samples.csv line 2: id 1 is not one of the bodies' ids 7, 3"


@pytest.mark.liggghts
def test_stock_liggghts_behind_the_protocol_writes_the_case_ids(
    liggghts: str, tmp_path: Path
) -> None:
    env = f"export LIGGGHTS={shlex.quote(liggghts)}\n"
    engine = _exec(tmp_path, PROGRAMS / "liggghts_engine.py", env=env)
    report = _check(engine, _with_ids(PAIR), None, tmp_path)
    _passes_with_ids(report)
    assert sorted(set(_sample_ids(tmp_path / "run"))) == sorted(IDS)
