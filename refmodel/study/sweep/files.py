"""Sweep files (``cases/sweeps/*.toml``, docs/sweeps.md), the command line's axes
(``--vary PATH=VALUES``), and what ``attrition sweep TARGET`` names: a sweep file, a
case file or a bundled case or sweep."""

from __future__ import annotations

import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, get_args

from refmodel.case.files import CASES_DIR, load_case
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.expect import SweepExpectError, parse_expect
from refmodel.study.sweep.spec import AxisSpec, Combine, Sweep, make_sweep
from refmodel.study.sweep.values import GENERATORS, Values, parse_values

#: bundled sweep files: ``cases/sweeps/*.toml``
SWEEPS_DIR = CASES_DIR / "sweeps"
_FILE_KEYS = ("case", "combine", "seed", "vary", "expect")


def parse_vary(text: str) -> AxisSpec:
    """One ``--vary PATH=VALUES`` (:func:`parse_values` has the value syntax)."""
    path, sep, values = text.partition("=")
    path = path.strip()
    if not sep or not path:
        raise SweepError(
            f"--vary {text!r}: expected PATH=VALUES, e.g. impact.angle=linspace:0:85:18"
        )
    try:
        return AxisSpec(path, parse_values(values.strip()), f"--vary {path}")
    except ValueError as err:
        raise SweepError(f"--vary {path}: {err}") from None


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _vary_table(source: str, k: int, table: Any) -> AxisSpec:
    where = f"{source}: vary[{k}]"
    label = f"{where} ({table.get('path')})" if isinstance(table, dict) else where
    if not isinstance(table, dict):
        raise SweepError(f"{where}: must be a table with path and one of {', '.join(GENERATORS)}")
    unknown = sorted(set(table) - {"path", *GENERATORS})
    if unknown:
        raise SweepError(
            f"{where}.{unknown[0]}: unknown key (known: path, {', '.join(GENERATORS)})"
        )
    path = table.get("path")
    if not isinstance(path, str) or not path:
        raise SweepError(f"{where}.path: required, the path of the field or impact helper varied")
    given = [g for g in GENERATORS if g in table]
    if len(given) != 1:
        raise SweepError(f"{where}: give exactly one of {', '.join(GENERATORS)}, not {len(given)}")
    kind = given[0]
    numbers = table[kind]
    if not isinstance(numbers, list) or not all(_number(x) for x in numbers):
        shape = "a list of numbers" if kind == "values" else "[start, stop, count]"
        raise SweepError(f"{where}.{kind}: must be {shape}")
    values = Values(kind, tuple(float(x) for x in numbers))
    try:
        values.check()
    except ValueError as err:
        raise SweepError(f"{where}.{kind}: {err}") from None
    return AxisSpec(path, values, label)


def find_case(text: str, relative_to: Path | None = None) -> Path:
    """A case file: ``text`` as a path (relative to ``relative_to`` if given), else the
    bundled case of that name; SweepError if neither exists."""
    path = Path(text)
    if relative_to is not None and not path.is_absolute():
        path = relative_to / path
    if path.is_file():
        return path
    bundled = CASES_DIR / f"{text}.toml"
    if "/" not in text and bundled.is_file():
        return bundled
    raise SweepError(f"'{text}' is neither a case file nor a bundled case's name")


def is_sweep_file(path: Path) -> bool:
    """Whether the TOML file ``path`` is a sweep file (it has ``[[vary]]``), not a case."""
    try:
        return "vary" in tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False  # the case loader says what is wrong with it


def find_input(text: str) -> tuple[Literal["case", "sweep"], Path]:
    """What ``attrition sweep TARGET`` names: a sweep file or a case file (a path),
    else a bundled case (:func:`find_case`), else a bundled sweep file (cases/sweeps/)
    of that name."""
    try:
        path = find_case(text)
    except SweepError:
        bundled = SWEEPS_DIR / f"{text}.toml"
        if "/" in text or not bundled.is_file():
            raise SweepError(f"'{text}' is not a file, a bundled case or a bundled sweep") from None
        return "sweep", bundled
    return ("sweep" if is_sweep_file(path) else "case"), path


def load_sweep_file(path: Path, seed: int | None = None) -> Sweep:
    """The sweep a sweep file defines (docs/sweeps.md); ``seed`` overrides its seed.
    SweepError (CaseError for its case) naming the file, the key and the reason."""
    source = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise SweepError(f"{source}: cannot read: {err.strerror}") from None
    except UnicodeDecodeError:
        raise SweepError(f"{source}: not UTF-8 text") from None
    except tomllib.TOMLDecodeError as err:
        raise SweepError(f"{source}: not valid TOML: {err}") from None
    unknown = sorted(set(data) - set(_FILE_KEYS))
    if unknown:
        raise SweepError(f"{source}: {unknown[0]}: unknown key (known: {', '.join(_FILE_KEYS)})")
    case_text = data.get("case")
    if not isinstance(case_text, str):
        raise SweepError(f"{source}: case: required, a bundled case's name or a case file's path")
    combine = data.get("combine", "product")
    if combine not in get_args(Combine):
        raise SweepError(f"{source}: combine: must be 'product' or 'zip', not {combine!r}")
    given_seed = data.get("seed")
    if given_seed is not None and not (
        isinstance(given_seed, int) and not isinstance(given_seed, bool) and given_seed >= 0
    ):
        raise SweepError(f"{source}: seed: must be a whole number >= 0")
    vary = data.get("vary")
    if not isinstance(vary, list) or not vary:
        raise SweepError(f"{source}: vary: required, one [[vary]] table an axis")
    axes = [_vary_table(source, k, t) for k, t in enumerate(vary)]
    try:
        case_path = find_case(case_text, relative_to=path.parent)
    except SweepError as err:
        raise SweepError(f"{source}: case: {err}") from None
    expect = data.get("expect", [])
    if not isinstance(expect, list):
        raise SweepError(f"{source}: expect: must be [[expect]] tables")
    try:
        expectations = tuple(parse_expect(source, k, t) for k, t in enumerate(expect))
    except SweepExpectError as err:
        raise SweepError(str(err)) from None
    case = load_case(case_path)
    sweep = make_sweep(
        case,
        axes,
        combine,
        seed if seed is not None else given_seed,
        name=path.stem,
        case_source=case_text,
    )
    sweep.expect = expectations
    return sweep


def sweep_from_arguments(
    target: str, vary: Sequence[str], zip_axes: bool, seed: int | None
) -> Sweep:
    """The sweep a command line names: a sweep file (no ``vary``/``zip_axes`` then), or
    a case (file or bundled name) with ``--vary`` axes. SweepError or CaseError."""
    kind, path = find_input(target)
    if kind == "sweep":
        if vary or zip_axes:
            raise SweepError(f"{path} is a sweep file: give its axes there, not --vary/--zip")
        return load_sweep_file(path, seed)
    axes = [parse_vary(v) for v in vary]
    return make_sweep(load_case(path), axes, "zip" if zip_axes else "product", seed, None, target)
