"""The LAMMPS input writer: a validated case becomes a data file and an input script for
Debian's LAMMPS 20220106 (``pair_style granular``, ``fix wall/gran granular``).

LAMMPS scripts can run shell commands (``shell``, ``python``, ``print ... file``,
variables expanded from ``${}``, ``$()`` and ``v_``), so the rules of the LIGGGHTS
writer hold, with its validators (harness/script.py: ``number``, ``name``,
``file_name``): nothing of a case reaches the script but numbers formatted here from
validated floats and ints, and names checked against a strict pattern. Text fields such
as ``description`` never appear.

The setup, and why each choice (docs/harness.md, "LAMMPS"): per type pair
``hertz KN C tangential mindlin KT XGT MU damping tsuji`` with KN = 4/3 Y*, KT = 8 G*,
XGT = 2 sqrt(G*/Y*) and C solved from the restitution (refmodel.contact.lammps_damping,
the C the reference's lammps dialect damps with); the same for each plane wall and
particle type, in a ``fix wall/gran granular`` of its own.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from refmodel.case import Case, sphere_mass
from refmodel.contact import hertz_lammps
from refmodel.contact.hooke import hooke
from refmodel.contact.lammps_damping import damping_keyword
from refmodel.materials import PropertyTables, build_tables

from ..script import DUMP_COLUMNS, file_name, name, number, numbers, sample_dumps, wall_shear

#: the reference's normal models LAMMPS' ``granular`` expresses (its keyword for them)
NORMAL = {"hertz": "hertz", "hooke": "hooke"}
#: the reference's tangential mechanics LAMMPS expresses, for each normal model
TANGENTIAL = {
    ("hertz", "history"): "mindlin",
    ("hertz", "no_history"): "linear_nohistory",
    ("hooke", "history"): "linear_history",
    ("hooke", "no_history"): "linear_nohistory",
}


@dataclass(frozen=True)
class LammpsOptions:
    """What the script asks LAMMPS for (file names in the run folder)."""

    dump_file: str = "dump.atoms"
    #: the last step alone, when the step count is no multiple of output_every
    last_dump_file: str = "dump.last"
    data_file: str = "data.atoms"
    #: also dump every contact at every step (raw material for post-processing wear):
    #: the pairs (``compute pair/local``) and each wall fix's per-atom ``contacts``
    contacts: bool = False
    pair_contacts_file: str = "dump.pairs"
    wall_contacts_file: str = "dump.walls"

    def dumps(self, case: Case) -> tuple[tuple[str, int, str], ...]:
        """The dumps of the samples (harness.script.sample_dumps)."""
        return sample_dumps(case, self.dump_file, self.last_dump_file)


def _mechanics(case: Case) -> tuple[str, str]:
    """The case's normal model and tangential mechanics (history/attrition -> history)."""
    return case.contact.normal, case.contact.tangential_model.mechanics


def _uniform_types(case: Case) -> str | None:
    """Why hooke's per-pair stiffness is no constant of a type pair, else None."""
    seen: dict[int, tuple[float, float]] = {}
    for n, p in enumerate(case.bodies):
        first = seen.setdefault(p.type, (p.diameter, p.density))
        if first != (p.diameter, p.density):
            return (
                f"contact.normal = hooke: LIGGGHTS' Hooke stiffness depends on each "
                f"contact's m* and R*, LAMMPS' is one number a type pair, and particles of "
                f"type {p.type} differ in diameter or density ({case.label(n)})"
            )
    return None


def unsupported(case: Case) -> str | None:
    """What of ``case``'s mechanics LAMMPS' granular models cannot express (naming the
    case field), else None. Its wear is never run (LAMMPS has no attrition model)."""
    normal, tangential = _mechanics(case)
    if normal not in NORMAL:
        return f"contact.normal: LAMMPS' pair granular has no counterpart of '{normal}'"
    if (normal, tangential) not in TANGENTIAL:
        return (
            f"contact.tangential: LAMMPS' pair granular has no counterpart of '{tangential}' "
            f"(with normal {normal})"
        )
    if normal == "hooke":
        return _uniform_types(case)
    return None


@dataclass(frozen=True)
class Coefficients:
    """One contact's model in LAMMPS words: normal stiffness KN (N/m^2 for hertz, N/m for
    hooke), its damping argument (tsuji: C; velocity: the damping in N s/m), the
    tangential stiffness KT (the same units as KN; None for no history), the ratio XGT of
    tangential to normal damping, the friction coefficient MU."""

    normal: str
    kn: float
    damping_argument: float
    damping: str
    tangential: str
    kt: float | None
    xgt: float
    mu: float

    def words(self) -> str:
        kt = "" if self.kt is None else f"{number(self.kt)} "
        return (
            f"{self.normal} {number(self.kn)} {number(self.damping_argument)} "
            f"tangential {self.tangential} {kt}{number(self.xgt)} {number(self.mu)} "
            f"damping {self.damping}"
        )


def _type_body(case: Case, t: int) -> tuple[float, float] | None:
    """(radius, mass) of the particles of type ``t`` (uniform for hooke), None if none."""
    for p in case.bodies:
        if p.type == t:
            return p.radius, sphere_mass(p.diameter, p.density)
    return None


def coefficients(case: Case, tables: PropertyTables, ti: int, tj: int, wall: bool) -> Coefficients:
    """The LAMMPS model of contacts between types ``ti`` (a particle's) and ``tj`` (a
    particle's, or a wall's if ``wall``)."""
    inter = case.interaction(ti, tj)
    normal, tangential = _mechanics(case)
    y = float(tables.youngs_eff[ti - 1, tj - 1])
    g = float(tables.shear_eff[ti - 1, tj - 1])
    beta = float(tables.beta_eff[ti - 1, tj - 1])
    body_i = _type_body(case, ti)
    body_j = None if wall else _type_body(case, tj)
    if normal == "hooke" and body_i is not None and (wall or body_j is not None):
        # m*, R* are one value a type pair (unsupported() checks); a wall: m, R
        ri, mi = body_i
        reff, meff = (
            (ri, mi)
            if body_j is None
            else (
                ri * body_j[0] / (ri + body_j[0]),
                mi * body_j[1] / (mi + body_j[1]),
            )
        )
        vc = case.globals.characteristic_velocity
        assert vc is not None  # the validator requires it for hooke
        force = hooke(
            np.zeros(1),
            np.zeros(1),
            np.array([reff]),
            np.array([meff]),
            np.array([y]),
            np.array([float(tables.restitution_log[ti - 1, tj - 1])]),
            vc,
        )
        kn, gamman = float(force.kn[0]), float(force.gamman[0])
        # LIGGGHTS' hooke: kt = kn, gammat = gamman; `velocity` damps with its argument
        return Coefficients(
            "hooke",
            kn,
            gamman,
            "velocity",
            TANGENTIAL[("hooke", tangential)],
            kn if tangential == "history" else None,
            1.0,
            inter.coefficient_friction,
        )
    # hertz; also the pairs of a hooke case that no two bodies form (a type that only
    # walls have): LAMMPS wants every pair set, and these never act
    kn, kt, xgt = hertz_lammps.coefficients(y, g)
    # tsuji with the C whose p(C) is sqrt(5) |beta| (pair and wall alike: the wall's
    # evaluation of p may differ by an ulp, and the dialect knows it); e = 1: `velocity`
    # with 0, no damping at all (no C gives p(C) = 0 exactly)
    damping, damping_argument = damping_keyword(beta)
    return Coefficients(
        "hertz",
        kn,
        damping_argument,
        damping,
        TANGENTIAL[("hertz", tangential)],
        kt if tangential == "history" else None,
        xgt,
        inter.coefficient_friction,
    )


def particle_types(case: Case) -> list[int]:
    """The atom types that particles have, in increasing order."""
    return sorted({p.type for p in case.bodies})


def wall_fixes(case: Case) -> Iterator[tuple[str, int, int]]:
    """(fix ID, wall number from 1, particle type) of every wall and every particle type:
    ``fix wall/gran`` has one model for all its atoms, and the case one a type pair."""
    for k, _ in enumerate(case.walls, start=1):
        for t in particle_types(case):
            yield f"wall{number(k)}_t{number(t)}", k, t


def write_script(case: Case, options: LammpsOptions = LammpsOptions()) -> str:
    """The LAMMPS input script of ``case``'s mechanics; ValueError if LAMMPS cannot
    express them (:func:`unsupported`)."""
    reason = unsupported(case)
    if reason is not None:
        raise ValueError(reason)
    tables = build_tables(case)
    n = case.n_types
    dumps = [(dump_id, every, file_name(f)) for dump_id, every, f in options.dumps(case)]
    lines = [
        f"# generated from case {name(case.name)}",
        "units si",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f f f",
        # LIGGGHTS' setup: each pair once, on the rank that owns atom i
        "newton off",
        "comm_modify vel yes",
        f"read_data {file_name(options.data_file)}",
        f"neighbor {number(case.skin)} bin",
        "neigh_modify delay 0",
        "pair_style granular",
    ]
    for i in range(1, n + 1):
        for j in range(i, n + 1):
            c = coefficients(case, tables, i, j, wall=False)
            lines.append(f"pair_coeff {number(i)} {number(j)} {c.words()}")
    lines.append(f"timestep {number(case.simulation.timestep)}")
    for t in particle_types(case):
        lines.append(f"group type{number(t)} type {number(t)}")
    contacts = " contacts" if options.contacts else ""
    for fix_id, k, t in wall_fixes(case):
        w = case.walls[k - 1]
        c = coefficients(case, tables, t, w.type, wall=True)
        lines.append(
            f"fix {name(fix_id)} type{number(t)} wall/gran granular {c.words()} "
            f"{name(w.plane)} {number(w.offset)} NULL{wall_shear(w.velocity)}{contacts}"
        )
    g = case.simulation.gravity
    g_mag = math.sqrt(sum(v * v for v in g))
    if g_mag > 0.0:
        lines.append(f"fix grav all gravity {number(g_mag)} vector {numbers(v / g_mag for v in g)}")
    lines.append("fix integr all nve/sphere")
    # the reference samples the last step too: a second dump, every `steps` steps, when
    # output_every does not divide the step count; one `run` (a second would redo the
    # set-up force evaluation)
    for dump_id, every, dump in dumps:
        lines += [
            f"dump {dump_id} all custom {number(every)} {dump} {' '.join(DUMP_COLUMNS)}",
            f"dump_modify {dump_id} format float %.17g sort id",
        ]
    if options.contacts:
        lines += _contact_dumps(case, options)
    lines.append(f"run {number(case.simulation.steps)}")
    return "\n".join(lines) + "\n"


#: per pair of ``compute pair/local``: distance, force, the tangential force on atom i
#: (p1-p3) and the separation x_i - x_j (p10-p12), pair_granular.cpp ``single``
PAIR_CONTACT_VALUES = ("dist", "force", "p1", "p2", "p3", "p10", "p11", "p12")
#: per atom of a wall fix's ``contacts`` array: flag, force on the atom (3), contact
#: point (3), radius (fix_wall_gran.cpp ``post_force``)
WALL_CONTACT_COLUMNS = ("flag", "fx", "fy", "fz", "px", "py", "pz", "radius")


def _contact_dumps(case: Case, options: LammpsOptions) -> list[str]:
    """Every step: each pair within the force cutoff (``dump local``: the atom IDs, then
    :data:`PAIR_CONTACT_VALUES`), and each wall fix's contacts array per atom."""
    pair_file = file_name(options.pair_contacts_file)
    lines = [
        "compute contact_ids all property/local patom1 patom2",
        f"compute contact_pairs all pair/local {' '.join(PAIR_CONTACT_VALUES)}",
        "dump pairs all local 1 "
        + pair_file
        + " c_contact_ids[1] c_contact_ids[2] "
        + " ".join(f"c_contact_pairs[{k}]" for k in range(1, len(PAIR_CONTACT_VALUES) + 1)),
        "dump_modify pairs format float %.17g",
    ]
    fixes = [fix_id for fix_id, _, _ in wall_fixes(case)]
    if fixes:
        columns = [
            f"f_{name(fix_id)}[{k}]"
            for fix_id in fixes
            for k in range(1, len(WALL_CONTACT_COLUMNS) + 1)
        ]
        lines += [
            f"dump walls all custom 1 {file_name(options.wall_contacts_file)} id "
            + " ".join(columns),
            "dump_modify walls format float %.17g sort id",
        ]
    return lines
