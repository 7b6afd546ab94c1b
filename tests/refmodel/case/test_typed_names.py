"""The Literal types that name stages, settings and dialect switches (so that mypy
refuses a misspelt ``pipe.active("erosoin")`` or ``settings.on("use_velocity_limt")``)
name exactly what the code has at run time, and the checks at import that hold them to
it refuse a name forgotten."""

from __future__ import annotations

from dataclasses import fields
from typing import Literal, get_args

import pytest
from conftest import BUNDLED, variant

from refmodel.case import pipeline, tables
from refmodel.case.fields import Effect, OnOff
from refmodel.case.pipeline import StageName, compile_pipeline
from refmodel.case.tables import ContactSettings, OnOffField, SettingField
from refmodel.contact import registry
from refmodel.contact.dialect import Dialect


def test_on_off_field_is_every_on_off_setting() -> None:
    on_off = [
        name
        for name, info in ContactSettings.model_fields.items()
        if get_args(info.annotation) == get_args(OnOff)
    ]
    assert sorted(get_args(OnOffField)) == sorted(on_off)
    assert sorted(get_args(SettingField)) == sorted(ContactSettings.model_fields)
    assert not any(ContactSettings().on(name) for name in get_args(OnOffField))


def test_stage_name_is_every_stage_compiled() -> None:
    for name in BUNDLED:
        stages = [s.name for s in compile_pipeline(variant(name)).stages]
        assert sorted(stages) == sorted(get_args(StageName)), name


def test_switch_is_every_dialect_switch() -> None:
    names = list(get_args(registry.Switch))
    assert names == list(registry.SWITCHES) == [f.name for f in fields(Dialect)]


def test_a_name_left_out_of_a_literal_fails_the_import_check(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(tables, "OnOffField", Literal[get_args(OnOffField)[1:]])
    with pytest.raises(TypeError, match="OnOffField"):
        tables._check_setting_fields()
    monkeypatch.undo()
    monkeypatch.setattr(pipeline, "Effect", Literal[(*get_args(Effect), "sintering")])
    with pytest.raises(TypeError, match="each Effect once"):
        pipeline._check_stage_tables()
