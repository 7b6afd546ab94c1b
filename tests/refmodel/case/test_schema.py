"""One schema: every field of the case format and of the HTTP API documents itself on
its pydantic model; the field tables of cases/README.md are generated from it and must
match; what a field's documentation says requires it is what the validator requires;
the README's error examples are what the loader prints."""

from __future__ import annotations

import copy
import re
import tomllib
from typing import Any

import pydantic
import pytest
from conftest import ROOT, case_dict, drop, put, variant

from refmodel.case import schema_doc
from refmodel.case.bodies import Particle
from refmodel.case.errors import CaseError, field_path
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.case.outputs import PARTICLE_OUTPUTS
from refmodel.case.schema import field_doc, field_docs, tables, undocumented
from refmodel.case.tables import Globals, Interaction, Material
from refmodel.integrate.output import summary
from refmodel.integrate.runner import run_case
from service import schemas

README = ROOT / "cases" / "README.md"

#: the units in use, SI spelled one way ("1": dimensionless; None: not a quantity)
UNITS = {
    None,
    "1",
    "s",
    "m",
    "kg",
    "N",
    "Pa",
    "W",
    "J",
    "m/s",
    "m/s^2",
    "rad/s",
    "kg/m^3",
    "1/s",
    "1/(N m)",
    "1/(Pa m)",
}


def _api_models() -> list[type[pydantic.BaseModel]]:
    return [
        m
        for m in vars(schemas).values()
        if isinstance(m, type)
        and issubclass(m, pydantic.BaseModel)
        and m.__module__ == schemas.__name__
    ]


def test_readme_field_tables_match_the_schema() -> None:
    text = README.read_text(encoding="utf-8")
    generated = schema_doc.render(text)
    assert generated == text, (
        "cases/README.md's field tables differ from refmodel/case/; regenerate them with\n"
        f"    .venv/bin/{schema_doc.COMMAND}\n" + schema_doc.diff(text, generated)
    )


def test_a_changed_field_makes_the_readme_stale(monkeypatch: pytest.MonkeyPatch) -> None:
    """The check is not vacuous: a description or a bound changed in the model shows up
    as a changed row of its table."""
    text = README.read_text(encoding="utf-8")
    info = Interaction.model_fields["force_limit"]
    monkeypatch.setattr(info, "description", "A changed description.")
    changed = schema_doc.diff(text, schema_doc.render(text))
    assert "+| `forceLimit` | N | by useForceLimit on | ≥ 0 | A changed description. |" in changed
    assert changed.count("\n+|") == 1, changed


def test_a_table_without_its_block_is_named() -> None:
    text = README.read_text(encoding="utf-8")
    start = text.index("<!-- schema [globals]:")
    end = text.index("<!-- end schema [globals] -->") + len("<!-- end schema [globals] -->")
    with pytest.raises(schema_doc.SchemaDocError) as err:
        schema_doc.render(text[:start] + text[end:])
    assert "no block for the table [globals]" in str(err.value)
    assert "<!-- end schema [globals] -->" in str(err.value)
    assert schema_doc.COMMAND in str(err.value)


def test_the_generator_checks_and_writes(tmp_path: Any, capsys: pytest.CaptureFixture[str]) -> None:
    readme = tmp_path / "README.md"
    good = README.read_text(encoding="utf-8")
    stale = good.replace("| `forceLimit` | N |", "| `forceLimit` | kN |")
    readme.write_text(stale, encoding="utf-8")
    assert schema_doc.main(["--readme", str(readme)]) == 1
    out = capsys.readouterr()
    assert "-| `forceLimit` | kN |" in out.out and schema_doc.COMMAND in out.err
    assert readme.read_text(encoding="utf-8") == stale  # a check writes nothing
    assert schema_doc.main(["--readme", str(readme), "--write"]) == 0
    assert readme.read_text(encoding="utf-8") == good
    assert schema_doc.main(["--readme", str(readme)]) == 0


def test_every_case_and_api_field_is_documented() -> None:
    models = [t.model for t in tables(Case)] + _api_models()
    assert len(models) > 20
    assert [problem for m in models for problem in undocumented(m)] == []


def test_units_are_spelled_one_way() -> None:
    fields = [d for m in [t.model for t in tables(Case)] + _api_models() for d in field_docs(m)]
    assert {f.unit for f in fields} <= UNITS
    assert {o.unit for o in PARTICLE_OUTPUTS.values()} <= UNITS
    # every float is a quantity (a time series row holds columns of several units; an
    # expected value and its floor are in the unit of the quantity they name, a sweep
    # axis's numbers in its path's, a sweep's columns in their own, given beside them)
    varies = {
        ("TimeSeries", "rows"),
        ("Expectation", "value"),
        ("Expectation", "floor"),
        *(("SweepAxis", k) for k in ("values", "linspace", "logspace", "uniform", "loguniform")),
        ("SweepAxisResult", "arguments"),
        ("SweepAxisResult", "values"),
        ("SweepResponse", "columns"),
    }
    for f in fields:
        if "float" in str(f.info.annotation) and (f.model.__name__, f.name) not in varies:
            assert f.unit is not None, f"{f.model.__name__}.{f.attribute}"


# --- what the documentation says requires a field is what the validator requires -------


def _full(species: bool) -> dict[str, Any]:
    """normal_pw with every switch on that makes a property required, and every such
    property given (species: coatingSpeciesName, else coatingAttrition)."""
    d = case_dict("normal_pw")
    d["contact"]["normal"] = "hooke"
    d["globals"] = {"characteristicVelocity": 1.0}
    settings = d["contact"]["settings"]
    settings.update(useVelocityLimit="on", useForceLimit="on", useAttritionLimit="on")
    for inter in d["interactions"].values():
        inter.update(velocityLimit=0.1, forceLimit=0.1)
    for mat in d["materials"].values():
        mat["attritionLimit"] = 0.5
    if species:
        settings["coatingSpeciesName"] = "coat"
        for p in d["particles"]:
            p["species_mass"] = {"coat": 1e-7}
    else:
        settings["coatingAttrition"] = "on"
        d["globals"]["coatingInit"] = 0.01
        for mat in d["materials"].values():
            mat["maxMoisture"] = 0.1
    parse_case(d)  # valid as it stands
    return d


#: where each table's fields sit in normal_pw (its first entry)
WHERE: dict[type[pydantic.BaseModel], tuple[str | int, ...]] = {
    Interaction: ("interactions", "1-1"),
    Material: ("materials", "1"),
    Globals: ("globals",),
    Particle: ("particles", 0),
}
DOCUMENTED = [d for model in WHERE for d in field_docs(model)]


@pytest.mark.parametrize("doc", [d for d in DOCUMENTED if d.required_by], ids=lambda d: f"{d.name}")
def test_a_field_documented_as_required_by_a_setting_is_required(doc: Any) -> None:
    data = _full(species=doc.name == "species_mass")
    node = data
    for key in WHERE[doc.model]:
        node = node[key]
    del node[doc.name]
    with pytest.raises(CaseError) as err:
        parse_case(data, "x.toml")
    path = field_path((*WHERE[doc.model], doc.name))
    message = str(err.value)
    assert message.startswith(f"x.toml: {path}"), message
    # the setting the documentation names is the one the message names
    assert f"required by {doc.required_by.split(' (')[0]}" in message, message


def test_fields_documented_as_optional_are_not_required() -> None:
    """With every switch on, a case without any of the optional fields that document no
    requirement is valid."""
    optional = [d for d in DOCUMENTED if not d.required and not d.required_by]
    assert {d.name for d in optional} >= {"id", "velocity", "omega", "coating"}
    for species in (False, True):
        data = _full(species)
        for doc in optional:
            node = data
            for key in WHERE[doc.model]:
                node = node[key]
            node.pop(doc.name, None)
        parse_case(data)


def test_the_wear_api_requires_what_it_documents() -> None:
    for model in (schemas.WearRequest, schemas.WearBatchRequest):
        for key, prop in model.REQUIRES:
            assert field_doc(model, prop).required_by == f"{key} on"
        documented = {d.name for d in field_docs(model) if d.required_by}
        assert documented == {prop for _, prop in model.REQUIRES}


# --- the README's error examples ------------------------------------------------------


def _readme_example() -> dict[str, Any]:
    text = README.read_text(encoding="utf-8")
    block = re.search(r"```toml\n(.*?)```", text, re.S)
    assert block is not None
    return tomllib.loads(block.group(1))


#: the field path of each example line, and the change to the README's example case
EXAMPLES = {
    "materials.1.poissonsRatio": put("materials.1.poissonsRatio", 0.6),
    'interactions."1-2"': drop("interactions.1-2"),
    'interactions."1-1".velocityLimit': drop("interactions.1-1.velocityLimit"),
    "particles[1].position": put("particles.1.position", [0.002, 0.0, 0.005]),
}


def test_the_readme_error_examples_are_what_the_loader_prints() -> None:
    """Checks across tables are located at their field (no "(top level)")."""
    text = README.read_text(encoding="utf-8")
    block = re.search(r"For the example at the end of this page:\n\n```text\n(.*?)```", text, re.S)
    assert block is not None
    lines = block.group(1).splitlines()
    assert len(lines) == len(EXAMPLES)
    base = _readme_example()
    parse_case(base)
    for line in lines:
        path = line.removeprefix("cases/x.toml: ").split(": ")[0]
        data = copy.deepcopy(base)
        EXAMPLES[path](data)
        with pytest.raises(CaseError) as err:
            parse_case(data, "cases/x.toml")
        assert str(err.value) == line


# --- outputs --------------------------------------------------------------------------


def test_every_output_is_documented_once() -> None:
    assert set(schemas.ParticleSummary.model_fields) == set(PARTICLE_OUTPUTS)
    for name, out in PARTICLE_OUTPUTS.items():
        doc = field_doc(schemas.ParticleSummary, name)
        assert (doc.description, doc.unit, doc.required_by) == (
            out.description,
            out.unit,
            out.required_by,
        )
    # a short normal_pw with every output on: coatingAttrition, then the species instead
    short = {"simulation.duration": 1e-4, "contact.settings.heating_tangential_history": "on"}
    coating = {
        "contact.settings.coatingAttrition": "on",
        "globals.coatingInit": 0.01,
        "materials.1.maxMoisture": 0.0,
    }
    species = {
        "contact.settings.coatingSpeciesName": "coat",
        "particles[0].species_mass": {"coat": 1e-7},
    }
    written: set[str] = set()
    for changes in (coating, species):
        for row in summary(run_case(variant("normal_pw", **short, **changes)))["particles"]:
            written |= set(row)
    assert written == set(PARTICLE_OUTPUTS)
