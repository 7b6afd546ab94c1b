"""The case validator: malformed case files are rejected with a message that names the
file, the field and the reason; every bundled case loads; a case round-trips."""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from conftest import BUNDLED, CASES, ROOT, Mutation, drop, put

from refmodel.case.errors import CaseError
from refmodel.case.files import load_case, parse_case
from refmodel.case.model import Case
from refmodel.case.tables import ContactSettings

# A valid two-type scene: two spheres of type 1 side by side above a wall of type 2.
BASE: dict[str, Any] = {
    "name": "probe",
    "description": "Two spheres above a plane wall.",
    "simulation": {
        "timestep": 1.0e-6,
        "duration": 1.0e-3,
        "gravity": [0.0, 0.0, -9.81],
        "output_every": 10,
    },
    "contact": {
        "normal": "hertz",
        "tangential": "history/attrition",
        "settings": {},
    },
    "materials": {
        "1": {"youngsModulus": 5.0e6, "poissonsRatio": 0.45},
        "2": {"youngsModulus": 5.0e7, "poissonsRatio": 0.3},
    },
    "interactions": {
        "1-1": {
            "coefficientRestitution": 0.9,
            "coefficientFriction": 0.3,
            "abrasiveWearSeverity": 1.0e-3,
            "erosiveWearSeverity": 1.0e-7,
        },
        "1-2": {
            "coefficientRestitution": 0.7,
            "coefficientFriction": 0.4,
            "abrasiveWearSeverity": 1.0e-3,
            "erosiveWearSeverity": 2.0e-7,
        },
        "2-2": {
            "coefficientRestitution": 0.9,
            "coefficientFriction": 0.3,
            "abrasiveWearSeverity": 0.0,
            "erosiveWearSeverity": 0.0,
        },
    },
    "particles": [
        {
            "type": 1,
            "diameter": 0.01,
            "density": 2500.0,
            "position": [-0.006, 0.0, 0.01],
            "velocity": [1.0, 0.0, 0.0],
        },
        {
            "type": 1,
            "diameter": 0.01,
            "density": 2500.0,
            "position": [0.006, 0.0, 0.01],
        },
    ],
    "walls": [{"type": 2, "plane": "zplane", "offset": 0.0}],
}


# --- a tiny TOML writer: every top-level key as `key = value`, tables inline ---------


def toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{json.dumps(str(k))} = {toml_value(v)}" for k, v in value.items())
        return "{" + items + "}"
    raise TypeError(f"cannot write {value!r} as TOML")


def to_toml(doc: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in doc.items())


def write_case(tmp_path: Path, data: dict[str, Any], stem: str | None = None) -> Path:
    """Write ``data`` as ``<stem>.toml``; the stem defaults to the case's name."""
    path = tmp_path / f"{stem or data.get('name', 'probe')}.toml"
    path.write_text(to_toml(data), encoding="utf-8")
    return path


def base() -> dict[str, Any]:
    return copy.deepcopy(BASE)


# --- mutations (put and drop: conftest.py) ------------------------------------------


def each_pair(field: str, value: Any) -> Mutation:
    def mutate(data: dict[str, Any]) -> None:
        for inter in data["interactions"].values():
            inter[field] = value

    return mutate


def rename_material(old: str, new: str) -> Mutation:
    def mutate(data: dict[str, Any]) -> None:
        data["materials"][new] = data["materials"].pop(old)

    return mutate


def copy_pair(old: str, new: str) -> Mutation:
    def mutate(data: dict[str, Any]) -> None:
        data["interactions"][new] = copy.deepcopy(data["interactions"][old])

    return mutate


def both(*mutations: Mutation) -> Mutation:
    def mutate(data: dict[str, Any]) -> None:
        for m in mutations:
            m(data)

    return mutate


@dataclass(frozen=True)
class Bad:
    id: str
    mutate: Mutation
    field: str  # the field path the message must name
    reason: str  # a fragment of the reason the message must give


COATING = both(
    put("contact.settings.coatingAttrition", "on"),
    put("materials.1.maxMoisture", 0.1),
    put("globals.coatingInit", 0.001),
)
SPECIES = both(
    put("contact.settings.coatingSpeciesName", "coat"),
    put("particles.0.species_mass", {"coat": 1.0e-6}),
    put("particles.1.species_mass", {"coat": 1.0e-6}),
)

BAD = [
    # the name
    Bad("name_bad_characters", put("name", "Probe-1"), "name", "should match pattern"),
    Bad("name_too_long", put("name", "a" * 81), "name", "at most 80 characters"),
    # unknown fields and enumerations
    Bad(
        "unknown_setting_typo",
        put("contact.settings.useVelocityLimt", "on"),
        "contact.settings.useVelocityLimt",
        "Extra inputs are not permitted",
    ),
    Bad("unknown_top_level_table", put("particle", {}), "particle", "Extra inputs"),
    Bad(
        "unknown_particle_field",
        put("particles.1.radius", 0.005),
        "particles.1.radius",
        "Extra inputs",
    ),
    Bad(
        "on_off_yes",
        put("contact.settings.useVelocityLimit", "yes"),
        "contact.settings.useVelocityLimit",
        "Input should be 'on' or 'off'",
    ),
    Bad(
        "on_off_bool",
        put("contact.settings.useForceLimit", True),
        "contact.settings.useForceLimit",
        "Input should be 'on' or 'off'",
    ),
    Bad("normal_model_unknown", put("contact.normal", "jkr"), "contact.normal", "'hertz'"),
    Bad(
        "tangential_unknown",
        put("contact.tangential", "attrition"),
        "contact.tangential",
        "'history/attrition'",
    ),
    Bad("wall_plane_unknown", put("walls.0.plane", "wplane"), "walls.0.plane", "'zplane'"),
    # materials
    # the model's bounds; LIGGGHTS' own are the harness's (harness/engines/liggghts/limits.py,
    # test_check.py)
    Bad(
        "poissons_ratio_above_half",
        put("materials.1.poissonsRatio", 0.6),
        "materials.1.poissonsRatio",
        "less than or equal to 0.5",
    ),
    Bad(
        "poissons_ratio_minus_one",
        put("materials.2.poissonsRatio", -1.0),
        "materials.2.poissonsRatio",
        "greater than -1",
    ),
    Bad(
        "youngs_modulus_zero",
        put("materials.2.youngsModulus", 0.0),
        "materials.2.youngsModulus",
        "greater than 0",
    ),
    Bad(
        "youngs_modulus_inf",
        put("materials.1.youngsModulus", math.inf),
        "materials.1.youngsModulus",
        "finite",
    ),
    Bad(
        "attrition_limit_above_one",
        both(
            put("contact.settings.useAttritionLimit", "on"),
            put("materials.1.attritionLimit", 1.5),
        ),
        "materials.1.attritionLimit",
        "less than or equal to 1",
    ),
    Bad(
        "max_moisture_negative",
        both(COATING, put("materials.1.maxMoisture", -0.1)),
        "materials.1.maxMoisture",
        "greater than or equal to 0",
    ),
    Bad(
        "material_types_gap",
        rename_material("2", "3"),
        "materials",
        "1..N without gaps",
    ),
    Bad("material_key_not_a_type", rename_material("2", "steel"), "materials", "atom types"),
    # interactions
    Bad(
        "restitution_zero",
        put("interactions.1-1.coefficientRestitution", 0.0),
        "interactions.1-1.coefficientRestitution",
        "greater than 0",
    ),
    Bad(
        "restitution_above_one",
        put("interactions.1-2.coefficientRestitution", 1.2),
        "interactions.1-2.coefficientRestitution",
        "less than or equal to 1",
    ),
    Bad(
        "friction_negative",
        put("interactions.2-2.coefficientFriction", -0.1),
        "interactions.2-2.coefficientFriction",
        "greater than or equal to 0",
    ),
    Bad(
        "erosive_severity_negative",
        put("interactions.1-2.erosiveWearSeverity", -1.0e-7),
        "interactions.1-2.erosiveWearSeverity",
        "greater than or equal to 0",
    ),
    Bad(
        "abrasive_severity_nan",
        put("interactions.1-1.abrasiveWearSeverity", math.nan),
        "interactions.1-1.abrasiveWearSeverity",
        "must be a finite number",
    ),
    Bad(
        "interaction_missing",
        drop("interactions.1-2"),
        'interactions."1-2"',
        "is missing",
    ),
    Bad(
        "interaction_twice_symmetric",
        copy_pair("1-2", "2-1"),
        'interactions."2-1"',
        "names the same type pair as '1-2'",
    ),
    Bad(
        "interaction_unknown_type",
        copy_pair("1-2", "1-3"),
        "interactions.1-3",
        "type 3 has no [materials] entry",
    ),
    Bad("interaction_bad_key", copy_pair("1-2", "1_2"), "interactions.1_2", "must look like 'I-J'"),
    Bad(
        "abrasive_severity_missing",
        drop("interactions.2-2.abrasiveWearSeverity"),
        'interactions."2-2".abrasiveWearSeverity',
        "required by tangential history/attrition",
    ),
    Bad(
        "erosive_severity_missing",
        drop("interactions.1-1.erosiveWearSeverity"),
        'interactions."1-1".erosiveWearSeverity',
        "required by tangential history/attrition",
    ),
    # switches and the properties they require
    Bad(
        "attrition_limit_missing",
        put("contact.settings.useAttritionLimit", "on"),
        "materials.1.attritionLimit",
        "required by useAttritionLimit on",
    ),
    Bad(
        "velocity_limit_missing",
        put("contact.settings.useVelocityLimit", "on"),
        'interactions."1-1".velocityLimit',
        "required by useVelocityLimit on",
    ),
    Bad(
        "velocity_limit_missing_on_one_pair",
        both(
            put("contact.settings.useVelocityLimit", "on"),
            each_pair("velocityLimit", 1.5),
            drop("interactions.2-2.velocityLimit"),
        ),
        'interactions."2-2".velocityLimit',
        "required by useVelocityLimit on",
    ),
    Bad(
        "force_limit_missing",
        both(
            put("contact.settings.useForceLimit", "on"),
            each_pair("forceLimit", 0.01),
            drop("interactions.1-2.forceLimit"),
        ),
        'interactions."1-2".forceLimit',
        "required by useForceLimit on",
    ),
    Bad(
        "max_moisture_missing",
        both(COATING, drop("materials.1.maxMoisture")),
        "materials.1.maxMoisture",
        "required by coatingAttrition on",
    ),
    Bad(
        "coating_init_missing",
        both(COATING, drop("globals.coatingInit")),
        "globals.coatingInit",
        "required by coatingAttrition on",
    ),
    Bad(
        "coating_init_missing_one_particle_coated",
        both(COATING, drop("globals.coatingInit"), put("particles.0.coating", 0.001)),
        "globals.coatingInit",
        "unless every particle sets coating",
    ),
    Bad(
        "coating_init_above_one",
        both(COATING, put("globals.coatingInit", 1.5)),
        "globals.coatingInit",
        "less than or equal to 1",
    ),
    Bad(
        "species_mass_missing",
        both(SPECIES, drop("particles.0.species_mass")),
        "particles[0].species_mass.coat",
        "required by coatingSpeciesName",
    ),
    Bad(
        "species_mass_other_species",
        both(SPECIES, put("particles.1.species_mass", {"x": 1e-6})),
        "particles[1].species_mass.coat",
        "required by coatingSpeciesName",
    ),
    Bad(
        "species_mass_above_particle_mass",
        both(SPECIES, put("particles.1.species_mass", {"coat": 1.0e-2})),
        "particles[1].species_mass.coat",
        "exceeds the particle's mass",
    ),
    Bad(
        "species_mass_negative",
        both(SPECIES, put("particles.0.species_mass", {"coat": -1e-6})),
        "particles.0.species_mass.coat",
        "greater than or equal to 0",
    ),
    Bad(
        "species_name_bad",
        put("contact.settings.coatingSpeciesName", "1coat"),
        "contact.settings.coatingSpeciesName",
        "should match pattern",
    ),
    Bad(
        "species_and_coating_attrition",
        both(SPECIES, put("contact.settings.coatingAttrition", "on")),
        "contact.settings",
        "two alternative ways",
    ),
    Bad(
        "setting_with_tangential_history",
        both(put("contact.tangential", "history"), put("contact.settings.useVelocityLimit", "on")),
        "settings.useVelocityLimit",
        "applies only to tangential 'history/attrition'",
    ),
    Bad(
        "heating_with_no_history",
        both(
            put("contact.tangential", "no_history"),
            put("contact.settings.heating_tangential_history", "on"),
        ),
        "settings.heating_tangential_history",
        "not 'no_history'",
    ),
    Bad(
        "hooke_without_characteristic_velocity",
        put("contact.normal", "hooke"),
        "globals.characteristicVelocity",
        "required by normal model hooke",
    ),
    Bad(
        "characteristic_velocity_zero",
        both(put("contact.normal", "hooke"), put("globals.characteristicVelocity", 0.0)),
        "globals.characteristicVelocity",
        "greater than 0",
    ),
    # particles and walls
    Bad(
        "diameter_negative",
        put("particles.0.diameter", -0.01),
        "particles.0.diameter",
        "greater than 0",
    ),
    Bad(
        "diameter_nan",
        put("particles.1.diameter", math.nan),
        "particles.1.diameter",
        "must be a finite number",
    ),
    Bad("density_zero", put("particles.1.density", 0.0), "particles.1.density", "greater than 0"),
    Bad(
        "velocity_inf",
        put("particles.1.velocity", [0.0, -math.inf, 0.0]),
        "particles.1.velocity.1",
        "finite",
    ),
    Bad(
        "position_two_components",
        put("particles.0.position", [0.0, 0.01]),
        "particles.0.position",
        "Field required",
    ),
    Bad("wall_offset_nan", put("walls.0.offset", math.nan), "walls.0.offset", "finite"),
    Bad(
        "gravity_inf",
        put("simulation.gravity", [0.0, 0.0, -math.inf]),
        "simulation.gravity.2",
        "finite",
    ),
    Bad(
        "particle_type_without_material",
        put("particles.1.type", 3),
        "particles[1].type",
        "type 3 has no [materials] entry",
    ),
    Bad(
        "wall_type_without_material",
        put("walls.0.type", 3),
        "walls[0].type",
        "type 3 has no [materials] entry",
    ),
    Bad("particle_type_zero", put("particles.0.type", 0), "particles.0.type", "greater than or"),
    Bad("particle_type_float", put("particles.0.type", 1.5), "particles.0.type", "integer"),
    Bad(
        "no_particles", put("particles", []), "particles", "at least one particle or particle block"
    ),
    Bad(
        "particle_ids_duplicate",
        both(put("particles.0.id", 7), put("particles.1.id", 7)),
        "particles",
        "ids must be unique",
    ),
    Bad(
        "particle_ids_partial",
        put("particles.1.id", 2),
        "particles",
        "give an id to every particle or to none",
    ),
    Bad("particle_id_zero", put("particles.0.id", 0), "particles.0.id", "greater than or"),
    Bad(
        # radii 5 mm and 2 mm: an overlap of 0.15 mm is within 5 % of the larger
        # radius but not of the smaller one
        "overlap_particle_particle",
        both(put("particles.1.diameter", 0.004), put("particles.1.position", [0.00085, 0.0, 0.01])),
        "particles[1].position",
        "overlaps particles[0] by 0.00015 m, more than 0.05 of the smaller radius",
    ),
    Bad(
        "overlap_particle_wall",
        put("particles.0.position", [-0.006, 0.0, 0.0047]),
        "particles[0].position",
        "overlaps walls[0] by 0.0003 m, more than 0.05 of its radius",
    ),
    # the simulation table
    Bad("no_simulation", drop("simulation"), "simulation", "Field required"),
    Bad("no_materials", drop("materials"), "materials", "Field required"),
    Bad("timestep_missing", drop("simulation.timestep"), "simulation.timestep", "Field required"),
    Bad("timestep_zero", put("simulation.timestep", 0.0), "simulation.timestep", "greater than 0"),
    Bad(
        "duration_below_a_timestep",
        put("simulation.duration", 4.0e-7),
        "simulation",
        "duration must be at least one timestep",
    ),
    Bad(
        "too_many_steps",
        put("simulation.duration", 1.0e3),
        "simulation",
        "more than 100000000",
    ),
    Bad(
        "output_every_zero",
        put("simulation.output_every", 0),
        "simulation.output_every",
        "greater than or equal to 1",
    ),
    Bad(
        "effect_unknown",
        put("simulation.effects", ["erosion", "wear"]),
        "simulation.effects.1",
        "Input should be 'erosion'",
    ),
    Bad(
        "effect_twice",
        put("simulation.effects", ["erosion", "abrasion", "erosion"]),
        "simulation",
        "effects lists an effect twice",
    ),
]


def shown(field: str) -> str:
    """A dotted path as messages print it: ``particles[0].type``, ``interactions."1-2".x``."""
    if '"' in field or " " in field:
        return field  # already in message form
    out = ""
    for part in field.split(".") if field else []:
        if part.isdigit() and out and not out.endswith("materials"):
            out += f"[{part}]"
        elif "-" in part:
            out += f'."{part}"'
        else:
            out += f".{part}" if out else part
    return out


def assert_rejected(path: Path, field: str, reason: str) -> str:
    with pytest.raises(CaseError) as info:
        load_case(path)
    msg = str(info.value)
    assert str(path) in msg, msg
    assert shown(field) in msg, msg
    assert reason in msg, msg
    return msg


def test_base_case_is_valid(tmp_path: Path) -> None:
    assert tomllib.loads(to_toml(BASE)) == BASE
    case = load_case(write_case(tmp_path, base()))
    assert case.name == "probe"
    assert case.n_types == 2


@pytest.mark.rule("R13", "R17")
@pytest.mark.parametrize("bad", BAD, ids=[b.id for b in BAD])
def test_malformed_case_is_rejected(tmp_path: Path, bad: Bad) -> None:
    data = base()
    bad.mutate(data)
    msg = assert_rejected(write_case(tmp_path, data), bad.field, bad.reason)
    assert msg.startswith(f"{tmp_path / data.get('name', 'probe')}.toml: "), msg


#: a field path as the loader prints it: particles[0].type, interactions."1-2".forceLimit
FIELD_PATH = re.compile(r'^[A-Za-z_][A-Za-z0-9_]*(\[\d+\]|\.[A-Za-z0-9_]+|\."[^"]+")*$')


@pytest.mark.parametrize("bad", BAD, ids=[b.id for b in BAD])
def test_every_problem_is_located_at_a_field(tmp_path: Path, bad: Bad) -> None:
    """Every line is ``<file>: <field path>: <reason>``, checks across tables too."""
    data = base()
    bad.mutate(data)
    path = write_case(tmp_path, data)
    with pytest.raises(CaseError) as info:
        load_case(path)
    for line in str(info.value).splitlines():
        where, _, reason = line.removeprefix(f"{path}: ").partition(": ")
        assert FIELD_PATH.match(where) and reason, line


def test_distinct_malformed_cases() -> None:
    assert len({b.id for b in BAD}) == len(BAD) >= 20


def test_toml_syntax_error(tmp_path: Path) -> None:
    path = tmp_path / "probe.toml"
    path.write_text('name = "probe"\n[simulation\ntimestep = 1e-6\n', encoding="utf-8")
    msg = assert_rejected(path, "", "not valid TOML")
    assert re.search(r"line \d+", msg), msg


def test_toml_nan_and_inf_literals(tmp_path: Path) -> None:
    """TOML's own ``nan`` and ``inf`` reach the validator as floats and are refused."""
    text = to_toml(base())
    for old, new in (('"offset" = 0.0', '"offset" = nan'), ("-9.81]", "-inf]")):
        assert text.count(old) == 1
        text = text.replace(old, new)
    path = tmp_path / "probe.toml"
    path.write_text(text, encoding="utf-8")
    msg = assert_rejected(path, "walls.0.offset", "must be a finite number")
    assert "simulation.gravity[2]: must be a finite number" in msg


def test_name_must_equal_file_stem(tmp_path: Path) -> None:
    path = write_case(tmp_path, base(), stem="other_name")
    assert_rejected(path, "name", "'probe' must equal the file stem 'other_name'")


def test_missing_name(tmp_path: Path) -> None:
    data = base()
    del data["name"]
    assert_rejected(write_case(tmp_path, data, stem="probe"), "name", "Field required")


def test_every_problem_is_reported(tmp_path: Path) -> None:
    """Field errors are listed one a line, each with the file and its field."""
    data = base()
    put("materials.1.poissonsRatio", 0.6)(data)
    put("particles.1.density", -1.0)(data)
    path = write_case(tmp_path, data)
    msg = assert_rejected(path, "materials.1.poissonsRatio", "less than or equal to 0.5")
    lines = msg.splitlines()
    assert len(lines) == 2
    assert all(line.startswith(f"{path}: ") for line in lines)
    assert "particles[1].density: Input should be greater than 0" in msg


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    assert_rejected(path, "", "cannot read")


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "probe.toml"
    path.write_bytes(b'name = "pr\xe9be"\n')
    assert_rejected(path, "", "not UTF-8 text")


ACCEPTED = [
    (
        "bounds_inclusive",
        both(
            put("interactions.1-1.coefficientRestitution", 1.0),
            put("materials.1.poissonsRatio", 0.5),
        ),
    ),
    # below LIGGGHTS' own bounds: valid scenes, not runnable in LIGGGHTS (test_check.py)
    (
        "below_liggghts_bounds",
        both(
            put("interactions.1-1.coefficientRestitution", 0.05),
            put("materials.2.youngsModulus", 1.0e6),
            put("materials.2.poissonsRatio", -0.3),
        ),
    ),
    (
        "hooke_below_liggghts_characteristic_velocity",
        both(put("contact.normal", "hooke"), put("globals.characteristicVelocity", 0.005)),
    ),
    # attritionLimit and maxMoisture are needed for particle types only (type 2 is a wall)
    (
        "attrition_limit_for_particle_types_only",
        both(
            put("contact.settings.useAttritionLimit", "on"), put("materials.1.attritionLimit", 0.0)
        ),
    ),
    (
        "coating_without_coating_init_when_every_particle_is_coated",
        both(
            COATING,
            drop("globals.coatingInit"),
            put("particles.0.coating", 0.001),
            put("particles.1.coating", 0.0),
        ),
    ),
    ("species", SPECIES),
    (
        "heating_with_tangential_history",
        both(
            put("contact.tangential", "history"),
            put("contact.settings.heating_tangential_history", "on"),
            put("contact.settings.useForceLimit", "off"),
        ),
    ),
    ("every_particle_has_an_id", both(put("particles.0.id", 5), put("particles.1.id", 2))),
    ("effects_subset", put("simulation.effects", ["abrasion", "heating"])),
    # the two spheres overlap by 0.2 mm, under 5 % of their 5 mm radius
    ("overlap_within_bound", put("particles.1.position", [0.0038, 0.0, 0.01])),
    ("particle_under_the_wall", put("particles.0.position", [-0.006, 0.0, -0.0052])),
]


def assert_kept(dumped: Any, given: Any, where: str = "case") -> None:
    """Every value the file ``given`` sets is in the loaded case's dump, unchanged: the
    validator accepted it as written rather than clipping or dropping it."""
    if isinstance(given, dict):
        assert isinstance(dumped, dict), where
        for key, value in given.items():
            assert key in dumped, f"{where}.{key} was dropped"
            assert_kept(dumped[key], value, f"{where}.{key}")
    elif isinstance(given, list | tuple):
        assert isinstance(dumped, list | tuple) and len(dumped) == len(given), where
        for k, (a, b) in enumerate(zip(dumped, given, strict=True)):
            assert_kept(a, b, f"{where}[{k}]")
    else:
        same = dumped == given and isinstance(dumped, bool) == isinstance(given, bool)
        assert same, f"{where}: {given!r} became {dumped!r}"


@pytest.mark.parametrize("mutate", [m for _, m in ACCEPTED], ids=[i for i, _ in ACCEPTED])
def test_valid_variant_is_accepted(tmp_path: Path, mutate: Mutation) -> None:
    """Each variant loads, and with every value it sets as written (the bounds
    inclusive, nothing clipped to a default or dropped)."""
    data = base()
    mutate(data)
    assert data != BASE  # the variant changes something
    case = load_case(write_case(tmp_path, data))
    assert_kept(case.model_dump(by_alias=True), data)


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_case_loads(name: str) -> None:
    case = load_case(CASES / f"{name}.toml")
    assert case.name == name
    assert case.description


def test_cases_are_bundled() -> None:
    assert len(BUNDLED) >= 16


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_case_round_trips(name: str) -> None:
    case = load_case(CASES / f"{name}.toml")
    assert parse_case(case.model_dump(by_alias=True)) == case


def test_round_trip_with_every_optional_field(tmp_path: Path) -> None:
    data = base()
    both(
        SPECIES,
        put("contact.settings.useVelocityLimit", "on"),
        each_pair("velocityLimit", 1.5),
        put("simulation.effects", ["erosion", "species"]),
        put("particles.0.id", 1),
        put("particles.1.id", 2),
        put("particles.0.omega", [0.0, 10.0, 0.0]),
        put("particles.1.surfaceLiquidContent", 0.2),
        put("particles.1.coating", 0.5),
    )(data)
    case = load_case(write_case(tmp_path, data))
    dumped = case.model_dump(by_alias=True)
    again = parse_case(dumped)
    assert isinstance(again, Case)
    assert again == case
    assert again.model_dump(by_alias=True) == dumped


def test_readme_example_is_valid(tmp_path: Path) -> None:
    """The annotated example in cases/README.md is a valid case."""
    readme = (ROOT / "cases" / "README.md").read_text(encoding="utf-8")
    block = re.search(r"```toml\n(.*?)```", readme, re.S)
    assert block is not None
    data = tomllib.loads(block.group(1))
    path = tmp_path / f"{data['name']}.toml"
    path.write_text(block.group(1), encoding="utf-8")
    case = load_case(path)
    assert len(case.bodies) >= 1 and case.simulation.steps >= 1
    assert_kept(case.model_dump(by_alias=True), data)


# --- gaps in the validator: written as it should behave -----------------------------


def test_material_key_leading_zero(tmp_path: Path) -> None:
    data = base()
    rename_material("1", "01")(data)
    assert_rejected(write_case(tmp_path, data), "materials", "01")


def test_duration_just_under_a_timestep(tmp_path: Path) -> None:
    data = base()
    put("simulation.duration", 6.0e-7)(data)
    assert_rejected(write_case(tmp_path, data), "simulation", "at least one timestep")


def test_particle_type_boolean(tmp_path: Path) -> None:
    data = base()
    put("particles.0.type", True)(data)
    assert_rejected(write_case(tmp_path, data), "particles.0.type", "integer")


def test_diameter_as_string(tmp_path: Path) -> None:
    data = base()
    put("particles.0.diameter", "0.01")(data)
    assert_rejected(write_case(tmp_path, data), "particles.0.diameter", "number")


# --- R17: the settings belong to history/attrition -----------------------------------

#: a value other than its default for each keyword; the others take "on"
NOT_DEFAULT = {"coatingSpeciesName": "coat"}
KEYWORDS = [f.alias for f in ContactSettings.model_fields.values()]
SEVERITIES = ("abrasiveWearSeverity", "erosiveWearSeverity")


@pytest.mark.rule("R17")
@pytest.mark.parametrize("tangential", ["history", "no_history"])
@pytest.mark.parametrize("keyword", [k for k in KEYWORDS if k != "heating_tangential_history"])
def test_a_keyword_of_history_attrition_is_refused_with_another_tangential_model(
    tmp_path: Path, keyword: str, tangential: str
) -> None:
    """Every keyword of the seed but heating_tangential_history is history/attrition's."""
    data = base()
    data["contact"] = {
        "tangential": tangential,
        "settings": {keyword: NOT_DEFAULT.get(keyword, "on")},
    }
    assert_rejected(
        write_case(tmp_path, data),
        f"settings.{keyword}",
        f"applies only to tangential 'history/attrition', not '{tangential}'",
    )


@pytest.mark.rule("R17", "R15")
def test_heating_belongs_to_history_too(tmp_path: Path) -> None:
    """heating_tangential_history is also a keyword of plain history, not of no_history."""
    data = base()
    data["contact"] = {"tangential": "history", "settings": {"heating_tangential_history": "on"}}
    case = load_case(write_case(tmp_path, data))
    assert case.contact.settings.on("heating_tangential_history")
    data["contact"]["tangential"] = "no_history"
    assert_rejected(
        write_case(tmp_path, data),
        "settings.heating_tangential_history",
        "applies only to tangential 'history' or 'history/attrition', not 'no_history'",
    )


@pytest.mark.rule("R17")
@pytest.mark.parametrize("field", SEVERITIES)
@pytest.mark.parametrize("pair", list(BASE["interactions"]))
def test_wear_severities_are_required_for_every_type_pair(
    tmp_path: Path, pair: str, field: str
) -> None:
    """history/attrition needs both severities of every type pair (the wall's too);
    without its wear, history needs neither."""
    data = base()
    del data["interactions"][pair][field]
    assert_rejected(
        write_case(tmp_path, data),
        f'interactions."{pair}".{field}',
        "required by tangential history/attrition",
    )
    data["contact"]["tangential"] = "history"
    kept = load_case(write_case(tmp_path, data)).interactions[pair]
    assert kept.model_dump(by_alias=True)[field] is None


@pytest.mark.rule("R17")
def test_zero_severities_are_valid(tmp_path: Path) -> None:
    """Zero is a severity like any other (it switches its stage off, test_pipeline.py)."""
    data = base()
    for pair in data["interactions"].values():
        pair.update({field: 0.0 for field in SEVERITIES})
    case = load_case(write_case(tmp_path, data))
    for inter in case.interactions.values():
        assert inter.abrasive_wear_severity == 0.0 and inter.erosive_wear_severity == 0.0
