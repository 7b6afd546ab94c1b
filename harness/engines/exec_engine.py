"""``--engine exec:PROGRAM``: any program as a production engine, through a protocol of
files (docs/harness.md, "Bring your own engine").

The harness asks ``PROGRAM --describe`` once for a JSON object (:class:`Description`:
name, version, the dialect of the contact model it speaks, whether it writes the wear
quantities, the protocol version it speaks). For each case it writes ``case.json`` (a
``/v1/simulate`` request body, :func:`case_json`) into an empty run folder and runs
``PROGRAM case.json RUN_DIR`` there, with stdin closed and a time-out; the program writes
``RUN_DIR/samples.csv``, one row a particle a sample, which :func:`read_samples` validates
and turns into the frames ``check_case`` compares with the reference; or (protocol 2)
``RUN_DIR/not_runnable.txt``, the reason it cannot run the case (:func:`read_refusal`).
"""

from __future__ import annotations

import csv
import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from harness.engines.dumps import VECTOR_COLUMNS, Frame, compared_quantities, quantity_columns
from harness.engines.process import EngineError, EngineNotRunnable, run_command
from harness.engines.protocol import EXEC_PREFIX, UnknownEngine, in_dialect
from refmodel.case.model import CHECK_QUANTITIES, Case
from refmodel.case.outputs import wear_outputs
from refmodel.case.pipeline import compile_pipeline
from refmodel.contact.dialect import DIALECTS as DIALECT_NAMES

CASE_FILE = "case.json"
SAMPLES_FILE = "samples.csv"
#: protocol 2: the program's answer that it cannot run the case, one line, the reason
REFUSAL_FILE = "not_runnable.txt"
MAX_REASON = 300
#: the protocol versions the harness speaks; a description without ``protocol`` is 1.
#: 2: ``id`` is the body's atom id (the case's ``particles[K].id``, else K + 1), and a
#: program may answer REFUSAL_FILE. 1: ``id`` is the body's 1-based position.
PROTOCOLS = (1, 2)
PROTOCOL = PROTOCOLS[-1]
DESCRIBE_TIMEOUT_S = 30.0
#: lines of the program's stderr a failed run's report shows
TAIL_LINES = 15
#: the dialects of the protocol: those of the production codes (refmodel's ``contact.dialect``)
DIALECTS = tuple(DIALECT_NAMES)
DESCRIPTION_FIELDS: dict[str, type] = {"name": str, "version": str, "dialect": str, "wear": bool}
#: the optional field of the description, and its value when absent
PROTOCOL_FIELD = "protocol"
MAX_NAME = 80

#: the columns every samples.csv has: the sample's step, the body's id, its state
REQUIRED_COLUMNS = ("step", "id", *(c for v in VECTOR_COLUMNS.values() for c in v))
#: the optional columns: radius (m), mass (kg), and the seed's names of the wear outputs
OPTIONAL_COLUMNS = ("radius", "mass") + tuple(
    q for q in CHECK_QUANTITIES if q not in VECTOR_COLUMNS and q not in ("radius", "mass")
)
MAX_LISTED = 5


class ExecEngineError(UnknownEngine):
    """``exec:PROGRAM`` names no usable engine: no such program, or a bad ``--describe``."""


@dataclass(frozen=True)
class Description:
    """What ``PROGRAM --describe`` prints: the program's name and version (shown in
    reports), the dialect of the contact model it runs (the reference runs the case in
    it), whether it writes the wear quantities (else only the mechanics are compared)
    and the protocol version it speaks (one of PROTOCOLS; 1 if not given)."""

    name: str
    version: str
    dialect: str
    wear: bool
    protocol: int = 1


def parse_description(text: str) -> Description:
    """The description printed by ``--describe`` (one JSON object with exactly the fields
    of :class:`Description`, ``protocol`` optional); ValueError saying what is wrong
    otherwise."""
    if not text.strip():
        raise ValueError("printed nothing, not a JSON object")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        shown = text.strip()[:60]
        raise ValueError(f"printed {shown!r}, not JSON ({err.msg}, char {err.pos})") from None
    if not isinstance(data, dict):
        raise ValueError(f"printed a JSON {type(data).__name__}, not an object")
    missing = [f for f in DESCRIPTION_FIELDS if f not in data]
    if missing:
        raise ValueError(f"no field {', '.join(missing)} (fields: {', '.join(DESCRIPTION_FIELDS)})")
    unknown = sorted(set(data) - set(DESCRIPTION_FIELDS) - {PROTOCOL_FIELD})
    if unknown:
        raise ValueError(f"unknown field {', '.join(unknown)}")
    protocol = data.get(PROTOCOL_FIELD, 1)
    if type(protocol) is not int or protocol not in PROTOCOLS:
        raise ValueError(
            f"{PROTOCOL_FIELD}: {protocol!r} is not a protocol version the harness speaks: "
            f"{', '.join(str(v) for v in PROTOCOLS)}"
        )
    for key, kind in DESCRIPTION_FIELDS.items():
        if not isinstance(data[key], kind):
            kind_name = "boolean" if kind is bool else "string"
            raise ValueError(f"{key}: {data[key]!r} is not a {kind_name}")
    for key in ("name", "version"):
        value = data[key]
        if not value or len(value) > MAX_NAME or not value.isprintable():
            raise ValueError(f"{key}: {value!r} is not 1 to {MAX_NAME} printable characters")
    dialect = data["dialect"]
    if dialect not in DIALECTS:
        raise ValueError(f"dialect: {dialect!r} is not one of {', '.join(DIALECTS)}")
    return Description(data["name"], data["version"], dialect, data["wear"], protocol)


@cache
def describe(program: str) -> Description:
    """``program --describe``, validated; read once a process (ExecEngineError)."""
    with tempfile.TemporaryDirectory(prefix="describe-") as tmp:
        try:
            proc = run_command([program, "--describe"], Path(tmp), DESCRIBE_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise ExecEngineError(
                f"{program} --describe: no answer in {DESCRIBE_TIMEOUT_S:g} s"
            ) from None
        except OSError as err:
            raise ExecEngineError(f"{program} --describe: cannot start: {err}") from None
    if proc.returncode != 0:
        tail = " | ".join(proc.stderr.strip().splitlines()[-3:])
        raise ExecEngineError(f"{program} --describe: exit status {proc.returncode}: {tail}")
    try:
        return parse_description(proc.stdout)
    except ValueError as err:
        raise ExecEngineError(f"{program} --describe: {err}") from None


def exec_engine(name: str) -> ExecEngine:
    """The engine ``exec:PROGRAM``: PROGRAM found as a shell finds it (on PATH, or a
    path, relative ones from the current folder) and described (ExecEngineError)."""
    program = name.removeprefix(EXEC_PREFIX)
    if not program:
        raise ExecEngineError(f"{name!r}: no program named (exec:PROGRAM)")
    found = shutil.which(program)
    if found is None:
        raise ExecEngineError(f"{name!r}: {program} is not an executable on PATH nor a path")
    found = os.path.abspath(found)
    return ExecEngine(name, found, describe(found))


def case_json(case: Case) -> str:
    """``case.json``: the ``/v1/simulate`` request body ``{"case": ...}``, every field of
    the case format written out (defaults too, null for 'absent'), particle blocks
    expanded into ``particles`` in body order so that a program needs no generator.
    ``Case.model_validate`` gives the case back (the same bodies)."""
    data = case.model_dump(by_alias=True, mode="json", exclude_unset=False)
    if case.particle_blocks:
        data["particles"] = [
            p.model_dump(by_alias=True, mode="json", exclude_unset=False) for p in case.bodies
        ]
        data["particle_blocks"] = []
    return json.dumps({"case": data}, indent=1, allow_nan=False) + "\n"


def sample_steps(case: Case) -> list[int]:
    """The steps the reference samples: 0, every ``output_every`` steps and the last."""
    sim = case.simulation
    return sorted({0, *range(sim.output_every, sim.steps + 1, sim.output_every), sim.steps})


def compared_columns(case: Case, wear: bool) -> set[str]:
    """The frame columns the comparison of ``case`` reads: the state, and with ``wear``
    those of the outputs the case's stages produce (harness.engines.dumps.
    compared_quantities; frictionalHeat is compared at the last step)."""
    told = compile_pipeline(case).staged_settings(case).settings if wear else None
    names = set(compared_quantities(told))
    if told is not None and "frictionalHeat" in wear_outputs(told):
        names.add("frictionalHeat")
    return {c for n in names for c in quantity_columns(n)}


def _frame_column(column: str) -> str:
    """The frame (dump) column of samples.csv's ``column``: ``f_attrition`` for
    ``attrition``, the same name for the state."""
    if column in REQUIRED_COLUMNS or column in ("radius", "mass"):
        return column
    return quantity_columns(column)[0]


def _listed(values: Sequence[object]) -> str:
    shown = ", ".join(str(v) for v in values[:MAX_LISTED])
    return shown + (" ..." if len(values) > MAX_LISTED else "")


def sample_ids(case: Case, protocol: int) -> tuple[int, ...]:
    """The ``id`` of each body, in body order, in samples.csv of a program speaking
    ``protocol``: its atom id (``Case.body_ids``: ``particles[K].id``, else K + 1) from
    protocol 2 on, its 1-based position in protocol 1."""
    return case.body_ids if protocol >= 2 else tuple(range(1, len(case.bodies) + 1))


def read_samples(path: Path, case: Case, needed: set[str], protocol: int = PROTOCOL) -> list[Frame]:
    """The frames of ``samples.csv`` (one a sample step, rows in body order, ``id`` the
    case's atom ids whatever the ``protocol``: :func:`sample_ids` maps them; columns
    named as the dump's) for ``case``; EngineError saying what is wrong otherwise.
    ``needed``: the frame columns the comparison reads (:func:`compared_columns`).
    Steps the reference does not sample are read and checked but never compared."""
    where = path.name
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise EngineError(f"no {where} in the run folder") from None
    except (OSError, UnicodeDecodeError) as err:
        raise EngineError(f"cannot read {where}: {err}") from None
    rows = csv.reader(text.splitlines())
    header = [h.strip() for h in next(rows, [])]
    if not any(header):
        raise EngineError(f"{where} is empty: no header row")
    for col in header:
        if header.count(col) > 1:
            raise EngineError(f"{where}: column {col!r} twice in the header")
        if col not in REQUIRED_COLUMNS and col not in OPTIONAL_COLUMNS:
            raise EngineError(
                f"{where}: unknown column {col!r} (known: {', '.join(REQUIRED_COLUMNS)}, "
                f"optional {', '.join(OPTIONAL_COLUMNS)})"
            )
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise EngineError(f"{where}: no column {', '.join(missing)} (required)")
    lacking = sorted(needed - {_frame_column(c) for c in header})
    if lacking:
        names = [c.removeprefix("f_") for c in lacking]
        raise EngineError(
            f"{where}: no column {', '.join(names)}, which the comparison of this case needs"
        )
    ids = sample_ids(case, protocol)
    known = set(ids)
    values = [c for c in header if c not in ("step", "id")]
    i_step, i_id = header.index("step"), header.index("id")
    i_values = [header.index(c) for c in values]
    # step -> id -> (line, values)
    by_step: dict[int, dict[int, tuple[int, list[float]]]] = {}
    for line, row in enumerate(rows, start=2):
        if not row:
            continue
        if len(row) != len(header):
            raise EngineError(
                f"{where} line {line}: {len(row)} fields, the header has {len(header)}"
            )
        step, body = (_integer(where, line, header[i], row[i]) for i in (i_step, i_id))
        if body not in known:
            raise EngineError(
                f"{where} line {line}: id {body} is not one of the bodies' ids {_ids(ids)}"
            )
        numbers = []
        for i in i_values:
            value = _number(where, line, header[i], row[i])
            if not math.isfinite(value):
                raise EngineError(
                    f"{where} line {line} (step {step}, id {body}), column {header[i]}: "
                    f"{row[i].strip()} is not finite"
                )
            numbers.append(value)
        at = by_step.setdefault(step, {})
        if body in at:
            raise EngineError(
                f"{where} line {line}: step {step}, id {body} again (first on line {at[body][0]})"
            )
        at[body] = (line, numbers)
    for step, at in sorted(by_step.items()):
        absent = [k for k in ids if k not in at]
        if absent:
            raise EngineError(f"{where}: step {step} has no row for id {_listed(absent)}")
    expected = sample_steps(case)
    absent_steps = [s for s in expected if s not in by_step]
    if absent_steps:
        raise EngineError(
            f"{where} has {len(expected) - len(absent_steps)} of the reference's "
            f"{len(expected)} sample steps (missing: step {_listed(absent_steps)})"
        )
    names = [_frame_column(c) for c in values]
    frames = []
    for step, at in sorted(by_step.items()):
        table = np.array([at[k][1] for k in ids], dtype=np.float64)
        # the case's atom ids, whatever the protocol numbered the rows with
        columns = {"id": np.array(case.body_ids, dtype=np.float64)}
        columns.update({name: table[:, c] for c, name in enumerate(names)})
        frames.append(Frame(step, columns))
    return frames


def _ids(ids: tuple[int, ...]) -> str:
    """``1..N`` for the ids 1..N in order, else the ids listed."""
    if ids == tuple(range(1, len(ids) + 1)):
        return f"1..{len(ids)}"
    return _listed(ids)


def read_refusal(path: Path) -> str:
    """The reason in a program's not_runnable.txt: one line of 1 to MAX_REASON printable
    characters (a final newline allowed); EngineError saying what is wrong otherwise."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        raise EngineError(f"cannot read {path.name}: {err}") from None
    reason = text.removesuffix("\n").strip()
    if not reason or "\n" in reason or len(reason) > MAX_REASON or not reason.isprintable():
        raise EngineError(
            f"{path.name}: not one line of 1 to {MAX_REASON} printable characters "
            f"(the reason the case is not runnable)"
        )
    return reason


def _integer(where: str, line: int, column: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise EngineError(
            f"{where} line {line}, column {column}: {text.strip()!r} is not an integer"
        ) from None


def _number(where: str, line: int, column: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise EngineError(
            f"{where} line {line}, column {column}: {text.strip()!r} is not a number"
        ) from None


def _tail(text: str) -> str:
    return "\n".join(text.strip().splitlines()[-TAIL_LINES:])


@dataclass
class ExecRun:
    """A finished run of the program: its folder, its output (stdout then stderr), the
    wall time (s) of writing case.json and running the program, and its samples."""

    workdir: Path
    log: str
    wall_s: float
    samples: list[Frame]

    def frames(self) -> list[Frame]:
        """The samples, one frame a step in step order (read and checked by the run)."""
        return self.samples


def prepare_run_folder(workdir: Path) -> None:
    """Make ``workdir`` an empty folder: a previous run's folder (it holds case.json) is
    emptied; any other folder with files in it is refused (EngineError)."""
    if workdir.is_dir() and any(workdir.iterdir()):
        if not (workdir / CASE_FILE).is_file():
            raise EngineError(
                f"run folder {workdir} holds files of another run (no {CASE_FILE}): "
                "empty it, or give another --report folder"
            )
        shutil.rmtree(workdir)
    workdir.mkdir(parents=True, exist_ok=True)


@dataclass(frozen=True)
class ExecEngine:
    """A program that runs a case as the protocol says (module docstring)."""

    #: ``exec:PROGRAM`` as given: what ``--engine`` took, and what reports show
    name: str
    #: the program's absolute path
    program: str
    description: Description
    where: str = "exec:PROGRAM: PROGRAM on PATH or a path (docs/harness.md)"

    @property
    def summary(self) -> str:
        d = self.description
        what = "mechanics and wear" if d.wear else "mechanics only"
        return f"{d.name} {d.version} through exec ({what}, {d.dialect} dialect)"

    def find(self, explicit: str | None = None) -> str | None:
        """The program (``exec:PROGRAM`` names it; ``explicit`` if given, found on PATH)."""
        return self.program if explicit is None else shutil.which(explicit)

    def not_runnable(self, case: Case) -> str | None:
        """None: the program says what it cannot run when asked to run it (protocol 2:
        not_runnable.txt; :meth:`run` raises EngineNotRunnable)."""
        return None

    def mechanics_only_reason(self, case: Case) -> str | None:
        """Why only the mechanics of ``case`` are compared: the program writes no wear
        (``"wear": false``), or the case's tangential model has none; else None."""
        if not self.description.wear:
            return f"{self.description.name} writes no wear quantities (--describe)"
        if not case.contact.tangential_model.wears:
            return f"the case's tangential model is {case.contact.tangential}"
        return None

    def reference_case(self, case: Case) -> Case:
        """``case`` in the program's dialect."""
        return in_dialect(case, self.description.dialect)

    def run(
        self,
        binary: str,
        case: Case,
        workdir: Path,
        timeout_s: float = 300.0,
        launcher: Sequence[str] | None = None,
    ) -> ExecRun:
        """Write ``case`` (in the program's dialect) as case.json into ``workdir`` (made
        empty), run ``binary case.json WORKDIR`` there behind ``launcher`` and read its
        samples.csv; EngineError saying what failed, EngineNotRunnable with the
        program's reason if it answered not_runnable.txt (protocol 2)."""
        started = time.perf_counter()
        prepare_run_folder(workdir)
        (workdir / CASE_FILE).write_text(case_json(self.reference_case(case)), encoding="utf-8")
        command = [*(launcher or ()), binary, CASE_FILE, str(workdir.resolve())]
        try:
            proc = run_command(command, workdir, timeout_s)
        except subprocess.TimeoutExpired:
            raise EngineError(f"{self.name} timed out after {timeout_s:g} s") from None
        except OSError as err:
            raise EngineError(f"{self.name}: cannot start {binary}: {err}") from None
        wall = time.perf_counter() - started
        log = proc.stdout + proc.stderr
        if proc.returncode != 0:
            how = (
                f"killed by signal {-proc.returncode}"
                if proc.returncode < 0
                else f"exit status {proc.returncode}"
            )
            raise EngineError(f"{self.name} failed ({how}):\n{_tail(proc.stderr)}")
        protocol = self.description.protocol
        refusal = workdir / REFUSAL_FILE
        if refusal.exists():
            if protocol < 2:
                raise EngineError(
                    f"{self.name}: {REFUSAL_FILE} needs protocol 2 (its --describe says {protocol})"
                )
            if (workdir / SAMPLES_FILE).exists():
                raise EngineError(
                    f"{self.name}: both {REFUSAL_FILE} and {SAMPLES_FILE}: refuse or run"
                )
            try:
                reason = read_refusal(refusal)
            except EngineError as err:
                raise EngineError(f"{self.name}: {err}") from None
            raise EngineNotRunnable(reason)
        wear = self.mechanics_only_reason(case) is None
        needed = compared_columns(case, wear)
        try:
            samples = read_samples(workdir / SAMPLES_FILE, case, needed, protocol)
        except EngineError as err:
            raise EngineError(f"{self.name}: {err}\n{_tail(proc.stderr)}") from None
        return ExecRun(workdir, log, wall, samples)
