"""The LAMMPS input writer (harness/engines/lammps/script.py): nothing of a case reaches a LAMMPS
script but validated numbers and names checked against a strict pattern (LAMMPS scripts
run shell commands: ``shell``, ``python``, ``print ... file``, ``${}``/``$()``/``v_``
variables), and the coefficients it writes are LIGGGHTS' contact law in LAMMPS' terms.

The force laws below are LAMMPS' own, written out from pair_granular.cpp and
fix_wall_gran.cpp (``compute``, ``granular``), and compared with the reference's
LIGGGHTS laws (refmodel.contact.hertz, .hooke)."""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np
import pytest
from conftest import BUNDLED, approx, case_dict, variant
from test_script_safety import ATTACKS

from harness.check.compare import mechanics_case
from harness.engines.lammps.engine import LammpsEngine
from harness.engines.lammps.script import LammpsOptions, unsupported, write_script
from harness.engines.liggghts.script import write_data
from refmodel.case.fields import sphere_mass
from refmodel.case.files import parse_case
from refmodel.case.materials import build_tables
from refmodel.case.model import Case
from refmodel.contact import registry
from refmodel.contact.base import NormalForce, TangentialForce, TangentialModel
from refmodel.contact.hertz import hertz
from refmodel.contact.hooke import hooke
from refmodel.contact.kinematics import Kinematics

#: p(C) of LAMMPS' tsuji damping, constant term first (pair_granular.cpp, coeff())
TSUJI = np.polynomial.Polynomial([1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218])


def _lammps(name: str, **changes: Any) -> Case:
    """A bundled case (with changes; another tangential model drops the settings of
    history/attrition) as the LAMMPS engine runs it: its mechanics."""
    if "contact.tangential" in changes:
        changes.setdefault("contact.settings", {})
    return mechanics_case(variant(name, **changes))


# --- Injection ------------------------------------------------------------------------


@pytest.mark.parametrize("attack", ATTACKS)
def test_free_text_never_reaches_the_script(attack: str) -> None:
    """``description`` and an expectation's ``note`` are free text: accepted, never
    written. (Every other string field is refused by the validator unless it matches
    its pattern or list: tests/harness/engines/test_script_safety.py; what does reach the script is
    checked token by token below.)"""
    data = case_dict("slide_to_roll")
    data["description"] = attack
    data["expect"][0]["note"] = attack
    case = mechanics_case(parse_case(data))
    options = LammpsOptions(contacts=True)
    for text in (write_script(case), write_script(case, options), write_data(case, "LAMMPS")):
        for word in ("shell", "python", "include", "print", "$", "rm -rf", "reboot"):
            assert word not in text


class _Hostile(TangentialModel):
    """A registered model whose name is a script line of its own."""

    name = "history\nshell touch /tmp/pwned"
    mechanics = "history\nshell touch /tmp/pwned"

    def force(
        self,
        kin: Kinematics,
        cn: NormalForce,
        slots: Mapping[str, np.ndarray],
        mu: np.ndarray,
        dt: float,
        update_history: bool,
        heating: bool,
        slip: np.ndarray,
    ) -> TangentialForce:
        return TangentialForce(ft=np.zeros_like(kin.vtr), p_diss=np.zeros(len(cn.fn)))


@pytest.fixture
def hostile_model() -> Iterator[str]:
    model = _Hostile()
    registry.register(model)
    try:
        yield model.name
    finally:
        registry.unregister(model)


def test_a_model_name_reaches_the_script_only_through_the_writer_s_own_table(
    hostile_model: str,
) -> None:
    """A model name is never written as given: a model LAMMPS has no counterpart of
    (here one registered under a hostile name) is not runnable, and the writer refuses
    it."""
    case = _lammps("oblique_pw_45", **{"contact.tangential": hostile_model})
    reason = LammpsEngine().not_runnable(case)
    assert reason is not None and reason.startswith("contact.tangential: ")
    with pytest.raises(ValueError, match="contact.tangential"):
        write_script(case)


#: the commands the writer emits, and every keyword it writes after them
COMMANDS = {
    "units", "atom_style", "atom_modify", "boundary", "newton", "comm_modify", "read_data",
    "neighbor", "neigh_modify", "pair_style", "pair_coeff", "timestep", "group", "fix",
    "dump", "dump_modify", "compute", "run",
}  # fmt: skip
KEYWORDS = {
    "si", "sphere", "map", "array", "f", "off", "vel", "yes", "bin", "delay", "granular",
    "hertz", "hooke", "tangential", "mindlin", "linear_history", "linear_nohistory",
    "damping", "tsuji", "velocity", "type", "all", "wall/gran", "xplane", "yplane",
    "zplane", "NULL", "shear", "x", "y", "z", "contacts", "gravity", "vector", "nve/sphere",
    "custom", "local", "format", "float", "%.17g", "sort", "id", "radius", "mass", "vx", "vy",
    "vz", "omegax", "omegay", "omegaz", "integr", "grav", "atoms", "last", "pairs", "walls",
    "property/local", "patom1", "patom2", "pair/local", "dist", "force", "p1", "p2", "p3",
    "p10", "p11", "p12", "contact_ids", "contact_pairs", "fx", "fy", "fz", "tqx", "tqy", "tqz",
}  # fmt: skip
NUMBER = re.compile(r"-?(?:\d+|\d+\.\d+(?:e[+-]\d+)?|\d+e[+-]\d+)")
#: the IDs the writer makes up: wall fixes, type groups, per-atom and local references
GENERATED = re.compile(r"wall\d+_t\d+|type\d+|f_wall\d+_t\d+\[\d\]|c_contact_(?:ids|pairs)\[\d+\]")


def _token_kind(token: str, files: set[str]) -> str | None:
    if token in KEYWORDS:
        return "keyword"
    if NUMBER.fullmatch(token) and math.isfinite(float(token)):
        return "number"
    if GENERATED.fullmatch(token):
        return "generated"
    if token in files:
        return "file"
    return None


def _scripts() -> Iterator[tuple[str, str, LammpsOptions]]:
    """Every bundled case LAMMPS runs, and variants for the rest of what the writer
    writes: hooke (and hooke's no_history), no_history, e = 1, a shearing wall, the
    contacts dumps, a last step off the sampling grid."""
    variants: dict[str, Case] = {name: mechanics_case(variant(name)) for name in BUNDLED}
    variants["no_history"] = _lammps("oblique_pw_45", **{"contact.tangential": "no_history"})
    variants["hooke_no_history"] = _lammps("hooke_pw", **{"contact.tangential": "no_history"})
    variants["elastic"] = _lammps(
        "oblique_pw_45", **{"interactions.1-2.coefficientRestitution": 1.0}
    )
    variants["shear"] = _lammps("slide_to_roll", **{"walls[0].velocity": [0.0, -0.25, 0.0]})
    variants["odd_steps"] = _lammps("normal_pw", **{"simulation.output_every": 7})
    for label, case in variants.items():
        if unsupported(case) is None:
            for options in (LammpsOptions(), LammpsOptions(contacts=True)):
                yield label, write_script(case, options), options


def test_every_token_of_every_script_is_a_keyword_a_number_or_a_checked_name() -> None:
    """Parse each script the writer makes: every line is a known command followed by
    keywords of the writer's own, finite numbers, IDs it made up from numbers, or its
    file names; the case's name (checked against its pattern) appears only in the
    opening comment."""
    seen = 0
    for label, script, options in _scripts():
        files = {
            options.data_file,
            options.dump_file,
            options.last_dump_file,
            options.contacts_file,
        }
        lines = script.splitlines()
        assert re.fullmatch(r"# generated from case [A-Za-z][A-Za-z0-9_]*", lines[0]), label
        for line in lines[1:]:
            command, *tokens = line.split()
            assert command in COMMANDS, (label, line)
            for token in tokens:
                assert _token_kind(token, files) is not None, (label, line, token)
        seen += 1
    assert seen >= 2 * len(BUNDLED)


# --- The contact law in LAMMPS' terms --------------------------------------------------


def _pair_coeffs(script: str) -> dict[tuple[int, int], list[str]]:
    """``pair_coeff I J WORDS`` -> {(I, J): WORDS}."""
    out = {}
    for line in script.splitlines():
        words = line.split()
        if words[0] == "pair_coeff":
            out[(int(words[1]), int(words[2]))] = words[3:]
    return out


def _wall_coeffs(script: str) -> dict[tuple[int, int], list[str]]:
    """``fix wallK_tT typeT wall/gran granular WORDS PLANE ...`` -> {(K, T): WORDS}."""
    out = {}
    for line in script.splitlines():
        m = re.match(r"fix wall(\d+)_t(\d+) type(\d+) wall/gran granular (.*)$", line)
        if m:
            assert m[2] == m[3]
            words = m[4].split()
            end = next(k for k, w in enumerate(words) if w.endswith("plane"))
            out[(int(m[1]), int(m[2]))] = words[:end]
    return out


def _lammps_law(
    words: list[str], wall: bool, delta: float, reff: float, meff: float
) -> dict[str, float]:
    """LAMMPS' normal stiffness kn (dF/d delta / 1.5 for hertz), normal and tangential
    damping and tangential stiffness of one contact (overlap ``delta``, R*, m*) under
    ``words`` (``hertz|hooke KN ARG``, ``damping MODEL``, ``tangential MODEL [KT] XGT
    MU``), as
    pair_granular.cpp / fix_wall_gran.cpp compute them."""
    normal, kn, arg = words[0], float(words[1]), float(words[2])
    damping = words[words.index("damping") + 1]
    t = words.index("tangential")
    model = words[t + 1]
    values = [float(w) for w in words[t + 2 : t + 5] if w not in ("damping", "tangential")]
    if model == "linear_nohistory":  # no stiffness
        kt, (xgt, mu) = None, values[:2]
    else:
        kt, xgt, mu = values[:3]
    a = math.sqrt(reff * delta)
    knfac = kn * a if normal == "hertz" else kn
    if damping == "tsuji":
        coeff = float(TSUJI(arg))  # coeff() (wall: init()) turns C into alpha
        damp = math.sqrt(meff * knfac)
    else:
        assert damping == "velocity"
        coeff, damp = arg, 1.0
    gamman = coeff * damp
    out = {"kn": knfac, "gamman": gamman, "gammat": xgt * gamman, "mu": mu}
    if kt is not None:
        out["kt"] = kt * a if model == "mindlin" else kt
    return out


def _reference_law(
    case: Case, ti: int, tj: int, delta: float, reff: float, meff: float
) -> NormalForce:
    t = build_tables(case)
    i, j = ti - 1, tj - 1
    args = (np.array([delta]), np.zeros(1), np.array([reff]), np.array([meff]))
    if case.contact.normal == "hooke":
        vc = case.globals.characteristic_velocity
        assert vc is not None
        return hooke(*args, t.youngs_eff[i, j], t.restitution_log[i, j], vc)
    return hertz(*args, t.youngs_eff[i, j], t.shear_eff[i, j], t.beta_eff[i, j])


def _rm(case: Case, t: int) -> tuple[float, float]:
    p = next(p for p in case.bodies if p.type == t)
    return p.radius, sphere_mass(p.diameter, p.density)


@pytest.mark.parametrize(
    "case",
    [
        _lammps("oblique_pw_45"),  # two types, a wall of the second
        _lammps("stream_on_layer"),  # two particle types, five walls
        _lammps("oblique_pp_30", **{"contact.tangential": "no_history"}),
        _lammps("hooke_pw"),
        _lammps("hooke_pw", **{"contact.tangential": "no_history"}),
        _lammps("chung_ooi_1_glass_headon"),
        _lammps("oblique_pw_45", **{"interactions.1-2.coefficientRestitution": 1.0}),
        _lammps("oblique_pw_45", **{"interactions.1-2.coefficientRestitution": 0.99995}),
        _lammps("oblique_pw_45", **{"interactions.1-2.coefficientRestitution": 0.06}),
    ],
    ids=lambda c: f"{c.name}-{c.contact.normal}-{c.contact.tangential}",
)
def test_the_written_coefficients_give_liggghts_contact_law(case: Case) -> None:
    """For every type pair two particles form and every wall with every particle type,
    LAMMPS' law under the written coefficients gives the reference's kn, kt, gamman,
    gammat and mu at two overlaps: the stiffnesses to 1e-14, the dampings to 1e-12 of
    sqrt(m* kn) (C is solved from the restitution; near e = 1 its last bit moves alpha,
    about 1e-5 there, by 1e-15)."""
    script = write_script(case)
    pairs, walls = _pair_coeffs(script), _wall_coeffs(script)
    types = sorted({p.type for p in case.bodies})
    assert set(pairs) == {
        (i, j) for i in range(1, case.n_types + 1) for j in range(i, case.n_types + 1)
    }
    assert set(walls) == {(k, t) for k in range(1, len(case.walls) + 1) for t in types}
    contacts = []
    for i in types:
        for j in types:
            if i <= j:
                (ri, mi), (rj, mj) = _rm(case, i), _rm(case, j)
                contacts.append(
                    (pairs[(i, j)], False, i, j, ri * rj / (ri + rj), mi * mj / (mi + mj))
                )
    for (k, t), words in walls.items():
        r, m = _rm(case, t)
        contacts.append((words, True, t, case.walls[k - 1].type, r, m))
    for words, wall, ti, tj, reff, meff in contacts:
        for delta in (1e-7 * reff, 1e-3 * reff):
            got = _lammps_law(words, wall, delta, reff, meff)
            ref = _reference_law(case, ti, tj, delta, reff, meff)
            # the damping at alpha = 1: alpha is solved to 1e-15 absolute
            scale = math.sqrt(meff * float(ref.kn[0]))
            assert got["kn"] == approx(float(ref.kn[0]), rel=1e-14), words
            assert got["gamman"] == approx(float(ref.gamman[0]), abs=1e-12 * scale), words
            assert got["gammat"] == approx(float(ref.gammat[0]), abs=1e-12 * scale), words
            if "kt" in got:
                assert got["kt"] == approx(float(ref.kt[0]), rel=1e-14), words
            assert got["mu"] == case.interaction(ti, tj).coefficient_friction


def test_a_perfectly_elastic_pair_has_no_damping_at_all() -> None:
    """e = 1: ``damping velocity`` with 0, exactly no damping (tsuji's fit would leave
    about 1e-15); the other pairs keep tsuji."""
    case = _lammps("oblique_pw_45", **{"interactions.1-2.coefficientRestitution": 1.0})
    walls = _wall_coeffs(write_script(case))
    words = walls[(1, 1)]
    assert words[2] == "0.0" and words[3:5] == ["damping", "velocity"]
    assert _pair_coeffs(write_script(case))[(1, 1)][3:5] == ["damping", "tsuji"]


#: where p decreases: its only real critical point (p' = 0) is at C = 1.11859
P_EDGE = float(max(r.real for r in TSUJI.deriv().roots() if r.imag == 0.0))


@pytest.mark.parametrize(
    ("e", "low", "high"),
    [(0.5, 0.0, 1.0), (0.06, -math.inf, 0.0), (0.9999, 1.0, P_EDGE)],
    ids=["e=0.5", "e=0.06", "e=0.9999"],
)
def test_the_tsuji_argument_is_solved_from_the_restitution(
    e: float, low: float, high: float
) -> None:
    """The script damps with the C whose p(C) is sqrt(5) |beta|, not with e, on the
    branch where p decreases: C is negative for e below 0.11 (p(0) = 1.2728) and above
    1 for e within 4e-4 of 1 (p(1) = 3e-4). Checked against LAMMPS' polynomial (TSUJI,
    written out from its source) and the root of p(C) - sqrt(5) |beta| there that
    NumPy's companion matrix finds."""
    case = _lammps("oblique_pw_45", **{"interactions.1-2.coefficientRestitution": e})
    c = float(_wall_coeffs(write_script(case))[(1, 1)][2])
    beta = math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi**2)
    target = math.sqrt(5.0) * abs(beta)
    assert low < c < high
    # measured: 2.9e-15 at e = 0.9999, where p is flattest (alpha is 3e-4 there)
    assert float(TSUJI(c)) == approx(target, abs=4e-15)
    (root,) = [r.real for r in (TSUJI - target).roots() if r.imag == 0.0 and r.real < P_EDGE]
    # the eigenvalues' own error: measured 6.6e-15, 6.2e-17, 3.9e-14 (e = 0.5, 0.06, 0.9999)
    assert c == approx(root, abs=2e-13)


# --- Dumps, walls, what LAMMPS cannot run ----------------------------------------------


def test_the_last_step_is_dumped_when_output_every_does_not_divide_the_steps() -> None:
    case = _lammps("normal_pw", **{"simulation.output_every": 7})  # 3000 steps
    dumps = [ln for ln in write_script(case).splitlines() if ln.startswith("dump ")]
    assert [d.split()[:5] for d in dumps] == [
        ["dump", "atoms", "all", "custom", "7"],
        ["dump", "last", "all", "custom", "3000"],
    ]
    assert write_script(case).splitlines()[-1] == "run 3000"


def test_a_shearing_wall_moves_in_its_plane() -> None:
    script = write_script(_lammps("sheared_bed"))
    (line,) = [ln for ln in script.splitlines() if ln.startswith("fix wall1_t1 ")]
    assert line.endswith("zplane 0.0 NULL shear x 0.2")


def test_a_hooke_case_whose_types_mix_sizes_is_not_runnable() -> None:
    data = case_dict("hooke_pw")
    second = dict(data["particles"][0], diameter=2 * data["particles"][0]["diameter"])
    second["position"] = [0.05, 0.0, 0.02]
    data["particles"].append(second)
    case = mechanics_case(parse_case(data))
    reason = LammpsEngine().not_runnable(case)
    assert reason is not None and reason.startswith("contact.normal: hooke's stiffness")
    assert "type 1" in reason
    with pytest.raises(ValueError, match="contact.normal"):
        write_script(case)


def test_lammps_runs_every_bundled_case_and_post_processes_the_wear_without_feedback() -> None:
    engine = LammpsEngine()
    for name in BUNDLED:
        case = variant(name)
        reason = engine.mechanics_only_reason(case)
        if name in (
            "species_mass_size",
            "heating_sliding",
        ):  # tests/harness/engines/test_postprocess.py
            assert reason is not None and reason.startswith("LAMMPS has no attrition model")
        else:
            assert reason is None, name
        assert engine.not_runnable(mechanics_case(case)) is None, name
