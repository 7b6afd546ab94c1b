"""Nothing from a case file reaches a LIGGGHTS script but validated numbers and names
that match a strict pattern: LIGGGHTS scripts can run shell commands (``shell``),
Python (``variable ... python``) and other files (``include``)."""

from __future__ import annotations

import copy
import re
from typing import Any

import pytest
from conftest import case_dict, variant

from harness.engines.liggghts.script import (
    ScriptOptions,
    file_name,
    name,
    number,
    write_data,
    write_script,
)
from refmodel.case.errors import CaseError
from refmodel.case.files import parse_case

ATTACKS = [
    "x\nshell rm -rf /",
    "shell touch /tmp/pwned",
    "coat\nvariable a python evil",
    "include /etc/passwd",
    "a b",
    "coat;shell ls",
    "$(reboot)",
    "coat&",
    "\u00e9t\u00e9",
]


def _set(data: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    out = copy.deepcopy(data)
    node: Any = out
    for key in path[:-1]:
        node = node.setdefault(key, {}) if isinstance(key, str) else node[key]
    node[path[-1]] = value
    return out


#: every string field of a case that could end up in a script, and the reason it is
#: refused (a regular expression): a name must match its pattern, a plane is one of a
#: list, a model one of the registry's
STRING_FIELDS = [
    (("name",), "String should match pattern"),
    (("contact", "settings", "coatingSpeciesName"), "String should match pattern"),
    (("walls", 0, "plane"), re.escape("Input should be 'xplane', 'yplane' or 'zplane'")),
    (("contact", "normal"), "no normal model .*; the models are 'hertz', 'hooke'"),
    (("contact", "tangential"), "no tangential model .*; the models are 'no_history', "),
]


def _shown(path: tuple[Any, ...]) -> str:
    """A field path as the error names it: ``walls[0].plane``."""
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path).lstrip(".")


@pytest.mark.parametrize("attack", ATTACKS)
@pytest.mark.parametrize(
    ("path", "reason"), STRING_FIELDS, ids=[".".join(map(str, p)) for p, _ in STRING_FIELDS]
)
def test_injection_in_a_string_field_is_refused_before_any_script(
    path: tuple[Any, ...], reason: str, attack: str
) -> None:
    data = _set(case_dict("normal_pw"), path, attack)
    with pytest.raises(CaseError, match="(?s)" + re.escape(f"{_shown(path)}: ") + reason):
        parse_case(data)


@pytest.mark.parametrize("attack", ATTACKS)
def test_injection_in_an_interaction_key_or_species_key_is_refused(attack: str) -> None:
    data = case_dict("species_mass_size")
    data["particles"][0]["species_mass"] = {attack: 1e-6}
    species = r"(?s)particles\[0\]\.species_mass\..*should match pattern"
    with pytest.raises(CaseError, match=species):
        parse_case(data)
    data = case_dict("normal_pw")
    data["interactions"][attack] = data["interactions"].pop("1-2")
    with pytest.raises(CaseError, match=r"(?s)interactions\..*: the key .* must look like 'I-J'"):
        parse_case(data)


def test_free_text_never_reaches_the_script() -> None:
    """``description`` is free text: it is accepted, and never written."""
    case = variant("normal_pw", description="shell rm -rf / ; include evil")
    for text in (
        write_script(case),
        write_script(case, ScriptOptions(tangential="history")),
        write_data(case),
    ):
        assert "shell" not in text and "include" not in text and "rm -rf" not in text


@pytest.mark.parametrize("attack", ATTACKS)
def test_the_writer_guards_its_own_inputs(attack: str) -> None:
    """A second line of defence: the writer's formatting functions refuse too."""
    with pytest.raises(ValueError):
        name(attack)
    with pytest.raises(ValueError):
        file_name(attack)
    with pytest.raises((TypeError, ValueError)):
        number(attack)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), True])
def test_numbers_are_finite_and_numeric(bad: Any) -> None:
    with pytest.raises((TypeError, ValueError)):
        number(bad)


def test_every_script_line_starts_with_a_known_command() -> None:
    """The writer emits only the commands it knows; a case cannot add one."""
    known = {
        "#",
        "atom_style",
        "atom_modify",
        "boundary",
        "newton",
        "communicate",
        "units",
        "read_data",
        "neighbor",
        "neigh_modify",
        "fix",
        "pair_style",
        "pair_coeff",
        "timestep",
        "run",
        "set",
        "dump",
        "dump_modify",
        "hard_particles",
    }
    for case_name in (
        "normal_pw",
        "coating_moisture",
        "species_mass_size",
        "bed_settling",
        "chung_ooi_1_glass_headon",
    ):
        for line in write_script(variant(case_name)).splitlines():
            assert line.split()[0] in known, line


def test_hard_particles_only_for_a_material_above_liggghts_bound() -> None:
    """LIGGGHTS refuses youngsModulus above 1e9 Pa in SI units without
    ``hard_particles yes``; the writer says it only when a material needs it."""
    assert "hard_particles yes" in write_script(variant("chung_ooi_1_glass_headon")).splitlines()
    assert "hard_particles" not in write_script(variant("normal_pw"))
    at_bound = variant("normal_pw", **{"materials.2.youngsModulus": 1.0e9})
    assert "hard_particles" not in write_script(at_bound)
