"""Restarts of the add-on: ``write_restart`` in one process, ``read_restart`` in another.

Three runs of a scene, each with a hand-made ending of the input writer's script:
``one`` runs N + M steps; ``two`` runs N, then M (a second ``run`` in the same
process); ``restart`` runs N and writes a restart file, then a fresh process reads it,
gives the settings again (pair style, walls, properties, fixes: a restart file keeps
none of them) and runs M. LIGGGHTS' own part is measured with stock ``history``: its
restart file keeps the contact history exactly (``restart`` equals ``two``), but a
new ``run`` re-evaluates the forces in its set-up with the full-step velocities, so a
contact that spans the split makes ``two`` (and so ``restart``) part from ``one``
(docs: read_restart, "granular pair styles"). The add-on's part: every per-particle
output and the state continue bit for bit like ``two`` wherever LIGGGHTS does, and
like ``one`` when no contact spans the split."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from conftest import variant

from harness.engines.dumps import read_dump_custom
from harness.engines.liggghts.engine import LiggghtsError, run_liggghts
from harness.engines.liggghts.script import (
    DUMP_COLUMNS,
    ScriptOptions,
    addon_settings,
    dump_columns,
    write_data,
    write_script,
)
from refmodel.case.model import Case

pytestmark = pytest.mark.liggghts

RESTART_FILE = "state.restart"
STATE = ("x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz")
Frames = dict[int, dict[str, np.ndarray]]


def _columns(case: Case, tangential: str | None) -> tuple[str, ...]:
    return DUMP_COLUMNS if tangential == "history" else dump_columns(addon_settings(case))


def _body(case: Case, tangential: str | None) -> list[str]:
    """The input writer's script of ``case`` up to its dumps and its ``run``."""
    lines = write_script(case, ScriptOptions(tangential=tangential)).splitlines()
    return [ln for ln in lines if not ln.startswith(("dump", "run ")) or ln == "run 0"]


def _dump(columns: tuple[str, ...], every: int, file: str) -> list[str]:
    return [
        f"dump d all custom {every} {file} {' '.join(columns)}",
        'dump_modify d format "%d %d' + " %.17g" * (len(columns) - 2) + '"',
    ]


def after_restart(body: list[str], keep_pair_style: bool = True) -> list[str]:
    """``body`` for a run that reads the restart file: ``read_restart`` for
    ``read_data``; without the ``run 0`` and ``set`` lines (they would overwrite the
    restored per-particle values); everything else given again, the pair style too
    unless ``keep_pair_style`` is false."""
    out = []
    for line in body:
        if line.startswith("read_data"):
            out.append(f"read_restart {RESTART_FILE}")
        elif line == "run 0" or line.startswith("set "):
            continue
        elif keep_pair_style or not line.startswith(("pair_style", "pair_coeff")):
            out.append(line)
    return out


def _frames(path: Path) -> Frames:
    frames: Frames = {}
    for f in read_dump_custom(path):
        frames.setdefault(f.step, f.columns)  # a second run dumps its first step again
    return frames


def _run(binary: str, case: Case, lines: list[str], work: Path) -> None:
    run_liggghts(binary, "\n".join(lines) + "\n", work, {"data.atoms": write_data(case)})


def split_runs(
    binary: str,
    case: Case,
    n: int,
    m: int,
    every: int,
    work: Path,
    tangential: str | None = None,
    kinds: tuple[str, ...] = ("one", "two", "restart"),
) -> dict[str, Frames]:
    """The dumps (every ``every`` steps) of the runs ``kinds`` of ``case``: ``one``
    (N + M steps), ``two`` (N, then M) and ``restart`` (N, write_restart; a fresh
    process: read_restart, M)."""
    body = _body(case, tangential)
    dump = _dump(_columns(case, tangential), every, "dump.atoms")
    scripts = {
        "one": [body + dump + [f"run {n + m}"]],
        "two": [body + dump + [f"run {n}", f"run {m}"]],
        "restart": [
            body + [f"run {n}", f"write_restart {RESTART_FILE}"],
            after_restart(body) + dump + [f"run {m}"],
        ],
    }
    frames = {}
    for kind in kinds:
        for lines in scripts[kind]:
            _run(binary, case, lines, work / kind)
        frames[kind] = _frames(work / kind / "dump.atoms")
    return frames


def _after(frames: Frames, n: int) -> list[int]:
    return [s for s in sorted(frames) if s > n]


def _same(a: Frames, b: Frames, n: int, columns: tuple[str, ...]) -> list[tuple[int, str]]:
    """(step, column) of every dumped step after ``n`` where ``a`` and ``b`` differ."""
    assert _after(a, n) == _after(b, n) and _after(a, n)
    return [(s, c) for s in _after(a, n) for c in columns if not np.array_equal(a[s][c], b[s][c])]


#: (case, its changes, N, M, dump interval): each with a contact that wears across the
#: split, and state that a restart must carry
MID_CONTACT = {
    # a pair impact in progress: the pair's shear and touch stamp (erosion once per contact)
    "pp_impact": ("oblique_pp_30", {}, 1500, 800, 50),
    # a wall impact in progress: the wall's history
    "pw_impact": ("oblique_pw_45", {}, 1400, 800, 50),
    # the cap (reached at step 1960, after the split), heating's power and heat
    "limit_heating": (
        "attrition_limit_reached",
        {"contact.settings.heating_tangential_history": "on"},
        1000,
        1500,
        100,
    ),
    # coating, coating0, surfaceLiquidContent (the wet sphere's moisture gate); the dry
    # sphere's coating is worn off at step 1960
    "coating": ("coating_moisture", {}, 1000, 1500, 100),
    # species_mass, species_mass0, m0, r0, the shrunk mass and radius; the species
    # is worn off at step 1400
    "species_mass_size": ("species_mass_size", {}, 800, 1000, 100),
}


@pytest.mark.parametrize("scene", ["pp_impact", "pw_impact"])
def test_stock_liggghts_restarts_like_a_second_run_not_like_one_run(
    scene: str, liggghts: str, tmp_path: Path
) -> None:
    """LIGGGHTS' own part, stock ``tangential history``: the restart file keeps the
    contact history exactly (restart = two runs, bit for bit), but the second run's
    set-up force evaluation (full-step velocities, the shear not updated) changes the
    trajectory of a contact that spans the split (two runs != one run)."""
    name, changes, n, m, every = MID_CONTACT[scene]
    case = variant(name, **changes)
    runs = split_runs(liggghts, case, n, m, every, tmp_path, tangential="history")
    assert _same(runs["two"], runs["restart"], n, STATE) == []
    assert _same(runs["one"], runs["two"], n, STATE) != []


@pytest.mark.parametrize("scene", list(MID_CONTACT))
def test_the_add_on_restarts_like_a_second_run_bit_for_bit(
    scene: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """Every dumped column (state, attrition, flux and every output the settings
    enable) after read_restart equals the second run's in the same process."""
    name, changes, n, m, every = MID_CONTACT[scene]
    case = variant(name, **changes)
    runs = split_runs(liggghts_attrition, case, n, m, every, tmp_path, kinds=("two", "restart"))
    two, restart = runs["two"], runs["restart"]
    columns = _columns(case, None)[2:]
    assert _same(two, restart, n, columns) == []
    # not vacuous: state to restore, a contact wearing at the split and after it
    assert np.any(two[n]["f_attrition"] > 0.0)
    assert np.any(two[n]["f_attritionFlux"] > 0.0)
    assert np.any(two[n + every]["f_attritionFlux"] > 0.0)
    final = two[max(two)]["f_attrition"]
    assert np.any(final > two[n]["f_attrition"])
    if scene == "limit_heating":  # the cap, reached after the restart, exactly
        limit = case.material(1).attrition_limit
        assert limit is not None and np.all(final == limit)


def test_the_add_on_restarts_in_free_flight_like_one_run(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    """No contact spans the split (the spheres part at step 2423, the second meets
    a wall at step 4881): then LIGGGHTS' set-up changes nothing, and the restarted
    run equals one uninterrupted run bit for bit, wear of the pair before the split
    and of the wall after it included."""
    case = variant(
        "oblique_pp_30",
        **{
            "simulation.duration": 5e-3,
            "walls": [{"type": 1, "plane": "xplane", "offset": 0.013}],
        },
    )
    n = 3500
    runs = split_runs(
        liggghts_attrition, case, n, 10_000 - n, 50, tmp_path, kinds=("one", "restart")
    )
    one, restart = runs["one"], runs["restart"]
    assert _same(one, restart, n, _columns(case, None)[2:]) == []
    at_split = one[n]["f_attrition"]
    assert np.all(at_split > 0.0) and np.all(one[n]["f_attritionFlux"] == 0.0)
    final = one[max(one)]["f_attrition"]
    assert final[0] == at_split[0] and final[1] > at_split[1]  # the wall wore sphere 2


def _restart_fails(
    binary: str, case: Case, second: list[str], work: Path, n: int = 200
) -> LiggghtsError:
    body = _body(case, None)
    _run(binary, case, body + [f"run {n}", f"write_restart {RESTART_FILE}"], work)
    with pytest.raises(LiggghtsError) as err:
        _run(binary, case, second + ["run 100"], work)
    return err.value


@pytest.mark.parametrize("name", ["oblique_pp_30", "oblique_pw_45"])
def test_a_restart_without_the_pair_style_is_refused(
    name: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """A restart file keeps the pair style's contact model but not its settings: the
    add-on stops with an error (a wall: when the wall is defined; pairs only: at the
    run's set-up) instead of running with settings and outputs missing (a wall used
    to crash in Modify::add_fix)."""
    case = variant(name)
    second = after_restart(_body(case, None), keep_pair_style=False)
    err = _restart_fails(liggghts_attrition, case, second, tmp_path)
    first, *rest = str(err).splitlines()
    assert first.startswith("LIGGGHTS failed (exit ") and "(exit 0)" not in first, first
    if case.walls:
        assert "fix wall/gran needs pair_style gran ... tangential history/attrition" in str(err)
    else:
        assert "pair_style gran restored by read_restart has no settings" in str(err)
    assert "after read_restart" in str(err)


def test_a_restart_under_other_accounting_settings_is_refused(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    """The per-particle state of a restart file holds for the accounting settings it
    was written with (here outputAttritionSeparate: attrition_erosive and _abrasive
    would start from zero beside a restored attrition); fix attrition/step keeps them
    in the file and refuses others. The same settings run (the tests above)."""
    case = variant("oblique_pw_45")
    second = [
        ln.replace(" outputAttritionSeparate on", "") for ln in after_restart(_body(case, None))
    ]
    assert second != after_restart(_body(case, None))
    err = _restart_fails(liggghts_attrition, case, second, tmp_path)
    assert "(exit 0)" not in str(err).splitlines()[0]
    assert "restart file was written with other accounting settings" in str(err)
    # the one that differs, named (LIGGGHTS appends "(file:line)")
    assert "differs in outputAttritionSeparate (" in str(err)
