"""The LIGGGHTS input writer: a validated case becomes a LIGGGHTS 3.8 input script.

LIGGGHTS scripts can run shell commands, so nothing from a case reaches the script
but numbers (formatted here from validated floats and ints) and names that match
a strict pattern. Text fields such as ``description`` never appear.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable
from dataclasses import dataclass

from harness.engines.dumps import quantity_columns
from harness.engines.liggghts.limits import LIGGGHTS_3_8
from refmodel.case.model import Case
from refmodel.case.outputs import STATE_COLUMNS, wear_outputs
from refmodel.case.pipeline import compile_pipeline
from refmodel.case.tables import ContactSettings, Globals, Interaction, OnOffField
from refmodel.contact import tangential_model

NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,63}$")
DUMP_COLUMNS = ("id", "type", *STATE_COLUMNS)
#: settings the add-on implements without a per-type-pair property of their own
#: (useAttritionLimit and coatingAttrition have per-type ones, written separately)
ADDON_OUTPUTS: tuple[tuple[str, OnOffField], ...] = (
    ("useAttritionLimit", "use_attrition_limit"),
    ("coatingAttrition", "coating_attrition"),
    ("outputAttritionSeparate", "output_attrition_separate"),
    ("heating_tangential_history", "heating_tangential_history"),
    ("changeParticleMass", "change_particle_mass"),
    ("changeParticleSize", "change_particle_size"),
)
#: the settings the add-on implements so far: (keyword, attribute, its pair property)
ADDON_SWITCHES: tuple[tuple[str, OnOffField, str], ...] = (
    ("useVelocityLimit", "use_velocity_limit", "velocity_limit"),
    ("useForceLimit", "use_force_limit", "force_limit"),
)


class UnsupportedByAddon(ValueError):
    """A case that the add-on's history/attrition cannot run yet; names what."""


def addon_settings(case: Case) -> ContactSettings:
    """The settings the add-on is told: the case's, with the setting of every stage that
    the compiled pipeline leaves out (``simulation.effects``, or nothing to wear) off, so
    that the add-on runs the same stages as the reference (Pipeline.staged_settings)."""
    return compile_pipeline(case).staged_settings(case).settings


def _addon_switches(case: Case) -> list[tuple[str, str, str]]:
    """(keyword, LIGGGHTS property, case field) of the add-on switches that are on."""
    s = case.contact.settings
    return [
        (key, Interaction.model_fields[field].alias or field, field)
        for key, attr, field in ADDON_SWITCHES
        if s.on(attr)
    ]


def addon_unsupported(case: Case) -> str | None:
    """What of ``case`` the add-on does not implement, else None (it runs the case)."""
    s = case.contact.settings
    implemented: set[str] = {attr for _, attr, _ in ADDON_SWITCHES} | {a for _, a in ADDON_OUTPUTS}
    implemented.add("coating_species_name")
    defaults = ContactSettings()
    for attr, info in ContactSettings.model_fields.items():
        if attr not in implemented and getattr(s, attr) != getattr(defaults, attr):
            return f"the add-on does not implement {info.alias} yet"
    if not s.on("coating_attrition") and any(
        p.coating is not None or p.surface_liquid_content for p in case.bodies
    ):
        # harmless for the reference, but the add-on would not write them anywhere
        return (
            "the add-on writes per-particle coating / surfaceLiquidContent only with "
            "coatingAttrition on"
        )
    return None


def _per_particle_sets(case: Case, s: ContactSettings) -> list[str]:
    """``set atom ID property/atom NAME VALUE`` for every particle whose initial coating
    or surfaceLiquidContent differs from the value its fix property/atom starts with
    (coatingInit, 0), and for every particle's species_mass (coatingSpeciesName);
    ``s``: the settings the add-on is told (:func:`addon_settings`)."""
    lines = []
    species = s.coating_species_name
    bodies = list(zip(case.body_ids, case.bodies, strict=True))
    if species is not None:
        for k, p in bodies:
            lines.append(
                f"set atom {number(k)} property/atom species_mass {number(p.species_mass[species])}"
            )
    if not s.on("coating_attrition"):
        return lines
    coating_init = case.globals.coating_init or 0.0
    for k, p in bodies:
        if p.coating is not None and p.coating != coating_init:
            lines.append(f"set atom {number(k)} property/atom coating {number(p.coating)}")
        if p.surface_liquid_content:
            lines.append(
                f"set atom {number(k)} property/atom surfaceLiquidContent "
                f"{number(p.surface_liquid_content)}"
            )
    return lines


def number(value: float | int) -> str:
    """A finite number written so that LIGGGHTS reads back the same double."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise TypeError(f"not a number: {value!r}")
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        raise ValueError(f"not a finite number: {value!r}")
    return repr(float(value))


def name(value: str) -> str:
    """A name checked against a strict pattern (letters, digits, underscore)."""
    if not NAME.fullmatch(value):
        raise ValueError(f"not an allowed name: {value!r}")
    return value


def file_name(value: str) -> str:
    """A plain file name in the run folder: no path, no spaces, no shell characters."""
    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}", value):
        raise ValueError(f"not an allowed file name: {value!r}")
    return value


def numbers(values: Iterable[float | int]) -> str:
    return " ".join(number(v) for v in values)


@dataclass(frozen=True)
class ScriptOptions:
    """What the script asks LIGGGHTS for. ``tangential`` overrides the case's model
    (stock LIGGGHTS knows only ``history`` and ``no_history``)."""

    dump_file: str = "dump.atoms"
    #: the last step alone, when the step count is no multiple of output_every
    last_dump_file: str = "dump.last"
    data_file: str = "data.atoms"
    tangential: str | None = None

    def dumps(self, case: Case) -> tuple[tuple[str, int, str], ...]:
        """The dumps a run of ``case`` writes (:func:`sample_dumps`)."""
        return sample_dumps(case, self.dump_file, self.last_dump_file)


def sample_dumps(
    case: Case, dump_file: str, last_dump_file: str
) -> tuple[tuple[str, int, str], ...]:
    """The dumps that give the reference's samples of ``case``, as (dump ID, every how
    many steps, file): every output_every steps, and, if the step count is no multiple
    of it, the last step in a file of its own (a dump every ``steps`` steps)."""
    sim = case.simulation
    sampled = ("atoms", sim.output_every, dump_file)
    if sim.steps % sim.output_every == 0:
        return (sampled,)
    return (sampled, ("last", sim.steps, last_dump_file))


def box(case: Case) -> tuple[list[float], list[float]]:
    """A box holding every particle's reach over the run and every wall."""
    lo = [math.inf] * 3
    hi = [-math.inf] * 3
    t = case.simulation.duration
    g = case.simulation.gravity
    for p in case.bodies:
        for d in range(3):
            reach = abs(p.velocity[d]) * t + 0.5 * abs(g[d]) * t * t + 2 * p.diameter
            lo[d] = min(lo[d], p.position[d] - reach)
            hi[d] = max(hi[d], p.position[d] + reach)
    for w in case.walls:
        lo[w.axis] = min(lo[w.axis], w.offset - 1e-3)
        hi[w.axis] = max(hi[w.axis], w.offset + 1e-3)
    return lo, hi


def wall_shear(velocity: tuple[float, float, float]) -> str:
    """`` shear DIM SPEED`` for a wall moving in its plane, else nothing."""
    for dim, speed in zip("xyz", velocity, strict=True):
        if speed != 0.0:
            return f" shear {dim} {number(speed)}"
    return ""


def _pair_matrix(case: Case, field: str) -> list[float]:
    n = case.n_types
    return [
        getattr(case.interaction(i, j), field) for i in range(1, n + 1) for j in range(1, n + 1)
    ]


def write_script(case: Case, options: ScriptOptions = ScriptOptions()) -> str:
    """The input script of ``case``: its normal model and the tangential model of
    ``options`` (default the case's). ``history`` and ``no_history`` run in stock
    LIGGGHTS; ``history/attrition`` needs the add-on (``liggghts-attrition``), and
    then the wear properties, settings and per-atom outputs are written too."""
    c = case.contact
    tangential = options.tangential or c.tangential
    # a model's name reaches the script only if LIGGGHTS (or the add-on) has the model
    if not LIGGGHTS_3_8.has_tangential(tangential, addon=True):
        raise ValueError(f"no LIGGGHTS tangential model {tangential!r}")
    if not LIGGGHTS_3_8.has_normal(c.normal):
        raise ValueError(f"no LIGGGHTS normal model {c.normal!r}")
    attrition = tangential_model(tangential).wears
    unsupported = addon_unsupported(case) if attrition else None
    if unsupported is not None:
        raise UnsupportedByAddon(unsupported)
    # the add-on runs the stages the reference runs (simulation.effects included)
    staged = compile_pipeline(case).staged_settings(case)
    told = staged.settings if attrition else c.settings
    model = f"model {c.normal} tangential {tangential}"
    # settings go after the model keywords in pair_style, at the end of fix wall/gran
    on = [key for key, _, _ in _addon_switches(case)] + [
        key for key, attr in ADDON_OUTPUTS if told.on(attr)
    ]
    settings = "".join(f" {key} on" for key in on) if attrition else ""
    if attrition and told.coating_species_name is not None:
        settings += f" coatingSpeciesName {name(told.coating_species_name)}"
    n = case.n_types
    dumps = [(dump_id, every, file_name(f)) for dump_id, every, f in options.dumps(case)]
    data_file = file_name(options.data_file)
    lines = [
        f"# generated from case {name(case.name)}",
        "atom_style granular",
        f"atom_modify map {atom_map(case)}",
        "boundary f f f",
        "newton off",
        "communicate single vel yes",
        "units si",
        *(["hard_particles yes"] if LIGGGHTS_3_8.hard_particles(case) else []),
        f"read_data {data_file}",
        f"neighbor {number(case.skin)} bin",
        "neigh_modify delay 0",
        "fix m1 all property/global youngsModulus peratomtype "
        + numbers(case.material(t).youngs_modulus for t in range(1, n + 1)),
        "fix m2 all property/global poissonsRatio peratomtype "
        + numbers(case.material(t).poissons_ratio for t in range(1, n + 1)),
        f"fix m3 all property/global coefficientRestitution peratomtypepair {number(n)} "
        + numbers(_pair_matrix(case, "coefficient_restitution")),
        f"fix m4 all property/global coefficientFriction peratomtypepair {number(n)} "
        + numbers(_pair_matrix(case, "coefficient_friction")),
    ]
    for field in c.normal_model.global_coefficients:  # characteristicVelocity for hooke
        value = getattr(case.globals, field)
        assert value is not None  # the validator requires what the normal model takes
        prop = name(str(Globals.model_fields[field].alias))
        lines.append(f"fix {prop} all property/global {prop} scalar {number(value)}")
    if attrition:
        wear = [
            ("abrasiveWearSeverity", "abrasive_wear_severity"),
            ("erosiveWearSeverity", "erosive_wear_severity"),
        ]
        wear += [(prop, field) for _, prop, field in _addon_switches(case)]
        for prop, field in wear:
            values = _pair_matrix(case, field)
            if field in staged.zeroed:  # the severity of a wear stage the pipeline leaves out
                values = [0.0] * len(values)
            lines.append(
                f"fix {prop} all property/global {prop} peratomtypepair {number(n)} "
                + numbers(values)
            )
        per_type = []
        if told.on("use_attrition_limit"):
            per_type.append(("attritionLimit", "attrition_limit"))
        if told.on("coating_attrition"):
            per_type.append(("maxMoisture", "max_moisture"))
            coating_init = case.globals.coating_init or 0.0
            lines.append(
                f"fix coatingInit all property/global coatingInit scalar {number(coating_init)}"
            )
        # a type only walls use needs no value (the validator asks only particle
        # types); LIGGGHTS wants one for every type: no limit, no moisture gate
        unused = {"attrition_limit": 1.0, "max_moisture": 0.0}
        for prop, field in per_type:
            values = [getattr(case.material(t), field) for t in range(1, n + 1)]
            values = [unused[field] if v is None else v for v in values]
            lines.append(f"fix {prop} all property/global {prop} peratomtype " + numbers(values))
    lines += [
        f"pair_style gran {model}{settings}",
        "pair_coeff * *",
        f"timestep {number(case.simulation.timestep)}",
    ]
    sets = _per_particle_sets(case, told) if attrition else []
    if sets:
        # LIGGGHTS 3.8 refuses `set ... property/atom` right after the fix property/atom
        # (created by pair_style) without a run in between; the set-up of `run 0`
        # updates no contact history and counts no wear (R9)
        lines += ["run 0", *sets]
    for k, w in enumerate(case.walls, start=1):
        lines.append(
            f"fix wall{number(k)} all wall/gran {model} primitive type {number(w.type)} "
            f"{name(w.plane)} {number(w.offset)}{wall_shear(w.velocity)}{settings}"
        )
    if attrition:
        # grants the step's wear requests of the pair and all wall passes (R6 clamp)
        lines.append("fix attrition_step all attrition/step")
    g = case.simulation.gravity
    g_mag = math.sqrt(sum(v * v for v in g))
    if g_mag > 0.0:
        lines.append(f"fix grav all gravity {number(g_mag)} vector {numbers(v / g_mag for v in g)}")
    columns = dump_columns(told) if attrition else DUMP_COLUMNS
    lines.append("fix integr all nve/sphere")
    # the reference samples the last step too; a second dump, every `steps` steps, adds
    # it when output_every does not divide the step count (ScriptOptions.dumps). One
    # `run` command either way: a second run would redo the set-up force evaluation and
    # a neighbour rebuild
    for dump_id, every, dump in dumps:
        lines += [
            f"dump {dump_id} all custom {number(every)} {dump} {' '.join(columns)}",
            f'dump_modify {dump_id} format "%d %d' + " %.17g" * (len(columns) - 2) + '"',
        ]
    lines.append(f"run {number(case.simulation.steps)}")
    return "\n".join(lines) + "\n"


def dump_columns(told: ContactSettings) -> tuple[str, ...]:
    """The dump columns of a history/attrition run with settings ``told``
    (:func:`addon_settings`): the state, and the add-on's fix of each wear output the
    settings enable (refmodel.case.outputs.wear_outputs)."""
    return (*DUMP_COLUMNS, *(c for name in wear_outputs(told) for c in quantity_columns(name)))


def write_data(case: Case, program: str = "LIGGGHTS") -> str:
    """The ``read_data`` file of ``case``: box, atoms (type, diameter, density,
    position) and velocities (with spins), for atom_style granular (LIGGGHTS) and
    sphere (LAMMPS: the same columns); ``program`` names the code in its title line.
    Atom ids are the case's (``body_ids``: a particle's ``id``, else its 1-based
    position), so the dumps name the particles as the case and the reference do."""
    lo, hi = box(case)
    lines = [
        f"{name(program)} data file of case {name(case.name)}",
        "",
        f"{number(len(case.bodies))} atoms",
        f"{number(case.n_types)} atom types",
        "",
        *(f"{number(lo[d])} {number(hi[d])} {ax}lo {ax}hi" for d, ax in enumerate("xyz")),
        "",
        "Atoms",
        "",
    ]
    bodies = list(zip(case.body_ids, case.bodies, strict=True))
    lines += [
        f"{number(k)} {number(p.type)} {number(p.diameter)} {number(p.density)} "
        f"{numbers(p.position)}"
        for k, p in bodies
    ]
    lines += ["", "Velocities", ""]
    lines += [f"{number(k)} {numbers(p.velocity)} {numbers(p.omega)}" for k, p in bodies]
    return "\n".join(lines) + "\n"


def atom_map(case: Case) -> str:
    """How LIGGGHTS and LAMMPS find an atom by its id (``atom_modify map``): ``array``, a
    table as long as the largest id, for the ids 1..N; ``hash`` where the case gives its
    own ids (``particles[K].id``): an array would take 4 bytes an id up to the largest
    (measured: 420 MB at id 1e8), a hash a few an atom. Both give the same bits."""
    return "hash" if any(p.id is not None for p in case.particles) else "array"
