"""The LAMMPS input writer: a validated case becomes a data file and an input script for
Debian's LAMMPS 20220106 (``pair_style granular``, ``fix wall/gran granular``).

LAMMPS scripts can run shell commands (``shell``, ``python``, ``print ... file``,
variables expanded from ``${}``, ``$()`` and ``v_``), so the rules of the LIGGGHTS
writer hold, with its validators (harness/engines/liggghts/script.py: ``number``, ``name``,
``file_name``): nothing of a case reaches the script but numbers formatted here from
validated floats and ints, and names checked against a strict pattern. Text fields such
as ``description`` never appear.

The setup, and why each choice (docs/harness.md, "LAMMPS"): per type pair
``hertz KN C damping tsuji tangential mindlin KT XGT MU`` with KN = 4/3 Y*, KT = 8 G*,
XGT = 2 sqrt(G*/Y*) and C solved from the restitution (Hooke: ``hooke KN GAMMA damping
velocity tangential linear_history KN 1 MU``), the coefficients the reference's lammps
dialect computes with (harness.engines.lammps.coefficients); the same for each plane wall and
particle type, in a ``fix wall/gran granular`` of its own.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

from harness.engines.lammps import coefficients as lammps
from harness.engines.lammps.coefficients import lammps_unsupported
from harness.engines.lammps.contacts import contact_columns
from harness.engines.liggghts.limits import id_above
from harness.engines.liggghts.script import (
    DUMP_COLUMNS,
    atom_map,
    file_name,
    name,
    number,
    numbers,
    sample_dumps,
    wall_shear,
)
from refmodel.case.model import Case
from refmodel.case.scene import Scene, build_scene

#: the words of harness.engines.lammps.coefficients' coefficients that are not numbers
COEFFICIENT_KEYWORDS = frozenset(
    {
        "hertz",
        "hooke",
        "damping",
        "tsuji",
        "velocity",
        "tangential",
        "mindlin",
        "linear_history",
        "linear_nohistory",
    }
)


@dataclass(frozen=True)
class LammpsOptions:
    """What the script asks LAMMPS for (file names in the run folder)."""

    dump_file: str = "dump.atoms"
    #: the last step alone, when the step count is no multiple of output_every
    last_dump_file: str = "dump.last"
    data_file: str = "data.atoms"
    #: also dump, at every step, what post-processing the wear needs: every atom's state,
    #: force and torque and each wall fix's ``contacts`` flag and axial force, in binary
    #: (harness.engines.lammps.contacts)
    contacts: bool = False
    contacts_file: str = "dump.contacts.bin"

    def dumps(self, case: Case) -> tuple[tuple[str, int, str], ...]:
        """The dumps of the samples (harness.engines.liggghts.script.sample_dumps)."""
        return sample_dumps(case, self.dump_file, self.last_dump_file)


#: LAMMPS' largest number of groups (src/group.cpp: MAX_GROUP), ``all`` included
MAX_GROUPS = 32
#: LAMMPS' largest atom id: 32-bit tagint (``lmp -h``: LAMMPS_SMALLBIG), and an id of
#: 2147483647 stops read_data with "One or more atom IDs is too big" (atom.cpp:892)
MAX_ATOM_ID = 2**31 - 2


def unsupported(case: Case, scene: Scene | None = None) -> str | None:
    """What of ``case`` LAMMPS cannot express as the reference's lammps dialect computes
    it (naming the case field), else None: harness.engines.lammps.coefficients.lammps_unsupported;
    and what this script cannot write: an atom id above MAX_ATOM_ID; LAMMPS has at most
    32 groups, ``all`` and one a particle type where there are walls. ``scene``: the
    case's, if built already."""
    too_large = id_above(case, MAX_ATOM_ID, "LAMMPS")
    if too_large is not None:
        return too_large
    types = len(particle_types(case))
    if case.walls and types > MAX_GROUPS - 1:
        return (
            f"walls: LAMMPS takes at most {MAX_GROUPS} groups, and a case with walls needs one "
            f"a particle type besides all ({types} types)"
        )
    return lammps_unsupported(case, scene)


def _checked(word: str) -> str:
    """A coefficient word as it may reach the script: one of COEFFICIENT_KEYWORDS, or a
    number, written anew by harness.engines.liggghts.script.number (ValueError for
    anything else)."""
    if word in COEFFICIENT_KEYWORDS:
        return word
    return number(float(word))


def coefficient_words(case: Case, scene: Scene, ti: int, tj: int, wall: bool) -> str:
    """The model of contacts between types ``ti`` (a particle's) and ``tj`` (a particle's,
    or with ``wall`` a wall's), 1-based, in LAMMPS' words (``hertz KN C damping tsuji
    tangential mindlin KT XGT MU`` ...): harness.engines.lammps.coefficients.coefficients, each word
    checked."""
    words = lammps.coefficients(case, scene, ti - 1, tj - 1, wall).words()
    return " ".join(_checked(w) for w in words)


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
    scene = build_scene(case)
    reason = unsupported(case, scene)
    if reason is not None:
        raise ValueError(reason)
    n = case.n_types
    dumps = [(dump_id, every, file_name(f)) for dump_id, every, f in options.dumps(case)]
    lines = [
        f"# generated from case {name(case.name)}",
        "units si",
        "atom_style sphere",
        f"atom_modify map {atom_map(case)}",
        "boundary f f f",
        # as LIGGGHTS' script: a pair across two ranks is computed on both
        "newton off",
        "comm_modify vel yes",
        f"read_data {file_name(options.data_file)}",
        f"neighbor {number(case.skin)} bin",
        "neigh_modify delay 0",
        "pair_style granular",
    ]
    for i in range(1, n + 1):
        for j in range(i, n + 1):
            words = coefficient_words(case, scene, i, j, wall=False)
            lines.append(f"pair_coeff {number(i)} {number(j)} {words}")
    lines.append(f"timestep {number(case.simulation.timestep)}")
    if case.walls:  # the wall fixes act on one type each (wall_fixes)
        for t in particle_types(case):
            lines.append(f"group type{number(t)} type {number(t)}")
    contacts = " contacts" if options.contacts else ""
    for fix_id, k, t in wall_fixes(case):
        w = case.walls[k - 1]
        words = coefficient_words(case, scene, t, w.type, wall=True)
        lines.append(
            f"fix {name(fix_id)} type{number(t)} wall/gran granular {words} "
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


def _contact_dumps(case: Case, options: LammpsOptions) -> list[str]:
    """Every step, every atom: the columns harness.engines.lammps.contacts reads
    (``contact_columns``), in binary (the file name ends in ``.bin``): the text of %.17g
    costs LAMMPS 3-7 s on an assembly's 4000 steps, the binary 0.2 s."""
    fixes = [(name(fix_id), k, t) for fix_id, k, t in wall_fixes(case)]
    columns = contact_columns(case, fixes)
    contacts_file = file_name(options.contacts_file)
    if not contacts_file.endswith(".bin"):
        raise ValueError(f"contacts_file {contacts_file!r}: a binary dump's name ends in .bin")
    return [
        f"dump contacts all custom 1 {contacts_file} {' '.join(columns)}",
        "dump_modify contacts sort id",
    ]
