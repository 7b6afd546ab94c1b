"""The add-on's refusals of inconsistent settings, with hand-written LIGGGHTS scripts.

fix attrition/step does one per-particle accounting a step for the pair style and
every wall, so they must agree on every setting that shapes it; coatingSpeciesName and
coatingAttrition are alternatives; and a wall's model needs the pair style's first.
Each refusal is a failed run (non-zero exit) with an ERROR line that names the
reason; each control, the same script with the settings agreeing, runs and wears."""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest
from conftest import approx

from harness.engines.dumps import read_dump_custom
from harness.engines.liggghts.engine import LiggghtsError, run_liggghts

pytestmark = pytest.mark.liggghts

#: one sphere (d = 1 cm, 2500 kg/m^3) falling obliquely onto the plane z = 0
DATA = """hand-written data file: one sphere above a plane

1 atoms
1 atom types

-0.02 0.02 xlo xhi
-0.02 0.02 ylo yhi
-0.01 0.035 zlo zhi

Atoms

1 1 0.01 2500.0 0.0 0.0 0.0052

Velocities

1 0.5 0.0 -0.5 0.0 0.0 0.0
"""

#: each accounting setting as written in pair_style / fix wall/gran, with what its
#: control needs: properties before the pair style, lines after it (before the walls)
ACCOUNTING = {
    "useAttritionLimit": (
        "useAttritionLimit on",
        ["fix aL all property/global attritionLimit peratomtype 0.5"],
        [],
    ),
    "coatingAttrition": (
        "coatingAttrition on",
        [
            "fix mM all property/global maxMoisture peratomtype 0.1",
            "fix cI all property/global coatingInit scalar 0.01",
        ],
        [],
    ),
    "outputAttritionSeparate": ("outputAttritionSeparate on", [], []),
    "heating_tangential_history": ("heating_tangential_history on", [], []),
    # one species, 1e-6 kg of it on the sphere (LIGGGHTS wants a run before `set`)
    "coatingSpeciesName": (
        "coatingSpeciesName coat",
        [],
        ["run 0", "set atom 1 property/atom species_mass 1e-6"],
    ),
    "changeParticleMass": ("changeParticleMass on", [], []),
    "changeParticleSize": ("changeParticleSize on", [], []),
}

CONSISTENCY = "pair_style gran and every fix wall/gran must use the same useAttritionLimit"
MODEL = "model hertz tangential history/attrition"


def script(
    pair: str,
    walls: list[str],
    properties: Sequence[str] = (),
    after_pair: Sequence[str] = (),
    pair_model: str = MODEL,
    columns: Sequence[str] = (),
) -> str:
    """A hand-written input: the sphere, its materials and wear severities,
    ``pair_style gran PAIR_MODEL PAIR``, one fix wall/gran a ``walls`` entry (its
    settings; the first the plane z = 0, the others out of reach), attrition/step,
    1500 steps of 1 us with a dump of the last (attrition and ``columns``)."""
    dumped = ("id", "type", "x", "y", "z", "f_attrition", *columns)
    lines = [
        "atom_style granular",
        "atom_modify map array",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        "read_data data.atoms",
        "neighbor 0.002 bin",
        "neigh_modify delay 0",
        "fix m1 all property/global youngsModulus peratomtype 5e6",
        "fix m2 all property/global poissonsRatio peratomtype 0.45",
        "fix m3 all property/global coefficientRestitution peratomtypepair 1 0.9",
        "fix m4 all property/global coefficientFriction peratomtypepair 1 0.3",
        "fix w1 all property/global abrasiveWearSeverity peratomtypepair 1 1e-3",
        "fix w2 all property/global erosiveWearSeverity peratomtypepair 1 1e-7",
        *properties,
        f"pair_style gran {pair_model} {pair}".rstrip(),
        "pair_coeff * *",
        "timestep 1e-6",
        *after_pair,
    ]
    for k, settings in enumerate(walls, start=1):
        z = 0.0 if k == 1 else 0.03
        lines.append(
            f"fix wall{k} all wall/gran {MODEL} primitive type 1 zplane {z} {settings}".rstrip()
        )
    lines += [
        "fix attrition_step all attrition/step",
        "fix integr all nve/sphere",
        f"dump d all custom 1500 dump.atoms {' '.join(dumped)}",
        'dump_modify d format "%d %d' + " %.17g" * (len(dumped) - 2) + '"',
        "run 1500",
    ]
    return "\n".join(lines) + "\n"


def refused(binary: str, text: str, work: Path) -> str:
    """The message of the run of ``text``, which must fail with a non-zero exit."""
    with pytest.raises(LiggghtsError) as err:
        run_liggghts(binary, text, work, {"data.atoms": DATA})
    message = str(err.value)
    first = message.splitlines()[0]
    assert re.fullmatch(r"LIGGGHTS failed \(exit [1-9][0-9]*\):", first), first
    return message


def runs_and_wears(binary: str, text: str, work: Path) -> dict[str, float]:
    """The last dump of the run of ``text``, which must run and wear the sphere."""
    run_liggghts(binary, text, work, {"data.atoms": DATA})
    final = read_dump_custom(work / "dump.atoms")[-1]
    assert final.step == 1500
    assert final.columns["f_attrition"][0] > 0.0
    return {k: float(v[0]) for k, v in final.columns.items()}


#: the sphere's initial mass (kg) and radius (m), from the data file
M0 = 2500.0 * math.pi / 6.0 * 0.01**3
R0 = 0.005
#: what each setting does to the worn sphere, seen in its outputs (dump columns); the
#: closed forms hold to 1.7e-16 (measured: coating and species mass to the bit, mass and
#: radius an ulp off), so to 1e-15, without pytest.approx's abs 1e-12 (1e-6 of the
#: species' 1e-6 kg)
EFFECTS: dict[str, tuple[tuple[str, ...], Callable[[dict[str, float]], bool]]] = {
    "useAttritionLimit": ((), lambda f: f["f_attrition"] <= 0.5),
    "coatingAttrition": (
        ("f_coating",),
        lambda f: f["f_coating"] == approx(0.01 - f["f_attrition"], rel=1e-15),
    ),
    "outputAttritionSeparate": (
        ("f_attrition_erosive", "f_attrition_abrasive"),
        lambda f: f["f_attrition_erosive"] > 0.0 and f["f_attrition_abrasive"] > 0.0,
    ),
    "heating_tangential_history": (("f_frictionalHeat",), lambda f: f["f_frictionalHeat"] > 0.0),
    "coatingSpeciesName": (
        ("f_species_mass",),
        lambda f: f["f_species_mass"] == approx(1e-6 - f["f_attrition"] * M0, rel=1e-15),
    ),
    "changeParticleMass": (
        ("mass",),
        lambda f: f["mass"] == approx(M0 * (1.0 - f["f_attrition"]), rel=1e-15),
    ),
    "changeParticleSize": (
        ("radius",),
        lambda f: f["radius"] == approx(R0 * (1.0 - f["f_attrition"]) ** (1 / 3), rel=1e-15),
    ),
}


@pytest.mark.parametrize("on", ["pair", "wall"])
@pytest.mark.parametrize("setting", list(ACCOUNTING))
def test_pair_and_wall_disagreeing_on_an_accounting_setting_is_refused(
    setting: str, on: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """The setting on in the pair style only, or in the wall only: refused when the
    wall is defined, before any run."""
    keyword, properties, _ = ACCOUNTING[setting]
    pair, wall = (keyword, "") if on == "pair" else ("", keyword)
    message = refused(liggghts_attrition, script(pair, [wall], properties), tmp_path)
    assert CONSISTENCY in message
    assert f"this one differs in {setting} (" in message  # that setting alone, named


def test_a_second_wall_disagreeing_is_refused(liggghts_attrition: str, tmp_path: Path) -> None:
    """Every wall: the pair and the first wall agree, the second does not."""
    keyword = "outputAttritionSeparate on"
    message = refused(liggghts_attrition, script(keyword, [keyword, ""]), tmp_path)
    assert CONSISTENCY in message
    assert "this one differs in outputAttritionSeparate (" in message


#: every accounting setting, in two groups: coatingSpeciesName and coatingAttrition
#: are alternatives
AGREEING = {
    "species": [s for s in ACCOUNTING if s != "coatingAttrition"],
    "coating": [s for s in ACCOUNTING if s != "coatingSpeciesName"],
}


@pytest.mark.parametrize("group", list(AGREEING))
def test_pair_and_walls_agreeing_run(group: str, liggghts_attrition: str, tmp_path: Path) -> None:
    """The control: the same settings on in the pair style and in two walls (every
    setting above on in one of the two groups) run, the sphere wears, and each
    setting's output shows its effect (from the sphere's initial values)."""
    chosen = AGREEING[group]
    keywords = " ".join(ACCOUNTING[s][0] for s in chosen)
    properties = [p for s in chosen for p in ACCOUNTING[s][1]]
    after_pair = [line for s in chosen for line in ACCOUNTING[s][2]]
    columns = [c for s in chosen for c in EFFECTS[s][0]]
    text = script(keywords, [keywords, keywords], properties, after_pair, columns=columns)
    final = runs_and_wears(liggghts_attrition, text, tmp_path)
    for setting in chosen:
        assert EFFECTS[setting][1](final), (setting, final)


@pytest.mark.parametrize("where", ["pair", "wall"])
def test_coating_species_and_coating_attrition_together_are_refused(
    where: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """coatingSpeciesName and coatingAttrition are alternatives, in the pair style and
    in a wall alike (the wall under a stock pair style: this check comes first)."""
    both = "coatingAttrition on coatingSpeciesName coat"
    _, properties, _ = ACCOUNTING["coatingAttrition"]
    text = (
        script(both, [], properties)
        if where == "pair"
        else script("", [both], properties, pair_model="model hertz tangential history")
    )
    message = refused(liggghts_attrition, text, tmp_path)
    assert "coatingSpeciesName and coatingAttrition are alternatives; use one" in message


def test_a_wall_without_the_pair_style_model_is_refused(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    """pair_style gran with stock ``history`` and an attrition wall: refused with the
    reason (it crashed in LIGGGHTS' Modify::add_fix before); the control, the same
    wall under pair_style history/attrition, runs."""
    text = script("", [""], pair_model="model hertz tangential history")
    message = refused(liggghts_attrition, text, tmp_path / "refused")
    assert (
        "fix wall/gran needs pair_style gran ... tangential history/attrition before it" in message
    )
    runs_and_wears(liggghts_attrition, script("", [""]), tmp_path / "control")
