"""``attrition check --engine exec:PROGRAM`` (harness/engines/exec_engine.py; docs/harness.md,
"Bring your own engine"): the example engines of tests/harness/engines/programs through the
protocol, and each defect of a program's output reported as what it is."""

from __future__ import annotations

import json
import shlex
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from conftest import BUNDLED, CASES, ROOT
from typer.testing import CliRunner

from attrition.cli import app
from harness.check.compare import CaseReport, check_case, mechanics_case, tolerance
from harness.engines.dumps import Frame
from harness.engines.exec_engine import (
    CASE_FILE,
    REFUSAL_FILE,
    SAMPLES_FILE,
    case_json,
    compared_columns,
    parse_description,
    prepare_run_folder,
    read_samples,
    sample_steps,
)
from harness.engines.process import EngineError
from harness.engines.registry import production_engine
from refmodel.case.files import load_case, with_changes
from refmodel.case.model import Case
from service.schemas import SimulateRequest

ENGINES = Path(__file__).resolve().parent / "programs"
EXAMPLE = ENGINES / "reference_engine.py"
BROKEN = ENGINES / "broken_engine.py"
LIGGGHTS_ADAPTER = ENGINES / "liggghts_engine.py"
sys.path.insert(0, str(ENGINES))
import reference_engine  # noqa: E402

runner = CliRunner()
PAIR, WALL = "chung_ooi_1_glass_headon", "chung_ooi_2_al_plane"


def _text(output: str) -> str:
    """The output with rich's line wrapping undone."""
    return " ".join(output.split())


def _engine(tmp_path: Path, script: Path, *args: str, env: str = "") -> str:
    """``exec:`` and a wrapper running ``script args`` with this interpreter and this
    checkout first on the path (the scripts' ``#!`` finds any python3 on PATH)."""
    wrapper = tmp_path / "-".join((script.stem, *args))
    command = " ".join(shlex.quote(a) for a in (sys.executable, str(script), *args))
    wrapper.write_text(
        f"#!/bin/sh\nexport PYTHONPATH={shlex.quote(str(ROOT))}${{PYTHONPATH:+:$PYTHONPATH}}\n"
        f'{env}exec {command} "$@"\n'
    )
    wrapper.chmod(0o755)
    return f"exec:{wrapper}"


def _check(engine: str, case: Case, tmp_path: Path) -> CaseReport:
    chosen = production_engine(engine)
    return check_case(case, chosen, chosen.find() or "", tmp_path / "run")


def _case(name: str, steps: int | None = None) -> Case:
    """A bundled case, cut to its first ``steps`` steps if given (each run of an example
    costs an interpreter's start and the reference run)."""
    case = load_case(CASES / f"{name}.toml")
    if steps is None:
        return case
    return with_changes(case, simulation={"duration": steps * case.simulation.timestep})


# -- case.json -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", BUNDLED)
def test_case_json_is_a_simulate_request_that_gives_the_case_back(name: str) -> None:
    case = load_case(CASES / f"{name}.toml")
    for sent in (case, mechanics_case(case)):
        data = json.loads(case_json(sent))
        assert SimulateRequest.model_validate(data).case.bodies == sent.bodies
        back = Case.model_validate(data["case"])
        assert back.bodies == sent.bodies
        if sent.particle_blocks:  # expanded: the same bodies, listed one by one
            assert back.particle_blocks == [] and back.particles == list(sent.bodies)
            rest = {"particles", "particle_blocks"}
            assert back.model_dump(exclude=rest) == sent.model_dump(exclude=rest)
        else:
            assert back == sent
            assert back.model_dump() == sent.model_dump()


def test_sample_steps_are_those_the_reference_records() -> None:
    from refmodel.integrate.runner import run_case

    for case in (_case(WALL), _case(WALL, 505)):  # 505: no multiple of output_every 10
        assert sample_steps(case) == run_case(case).samples.step
    assert sample_steps(_case(WALL, 505))[-3:] == [490, 500, 505]


# -- the example engine passes -------------------------------------------------------------


def test_the_example_passes_a_pair_and_a_wall_through_the_command(tmp_path: Path) -> None:
    report = tmp_path / "report"
    engine = _engine(tmp_path, EXAMPLE)
    paths = [str(CASES / f"{n}.toml") for n in (PAIR, WALL)]
    result = runner.invoke(app, ["check", *paths, "--engine", engine, "--report", str(report)])
    assert result.exit_code == 0, result.output
    assert "2 of 2 cases pass" in _text(result.output)
    data = json.loads((report / "report.json").read_text())
    for r in data["reports"]:
        assert r["engine"] == engine and r["mechanics_only"] is None
        names = {q["name"] for q in r["quantities"]}
        assert {"x", "v", "omega", "attrition", "attritionFlux"} <= names
        # the reference through the protocol: repr's text reads back every bit
        assert all(q["max_abs"] == 0.0 for q in r["quantities"]), r["quantities"]
    run = report / "runs" / PAIR
    assert sorted(p.name for p in run.iterdir()) == [CASE_FILE, SAMPLES_FILE]


@pytest.mark.parametrize(
    ("name", "outputs"),
    [
        ("species_mass_size", {"species_mass", "mass", "radius", "attrition_abrasive"}),
        ("heating_sliding", {"frictionalHeatingPower", "frictionalHeat"}),
        ("coating_moisture", {"coating", "surfaceLiquidContent"}),
    ],
)
def test_the_example_passes_every_wear_output(name: str, outputs: set[str], tmp_path: Path) -> None:
    report = _check(_engine(tmp_path, EXAMPLE), _case(name, 1000), tmp_path)
    assert report.passed, report.failure_message()
    compared = {q.name: q for q in report.quantities}
    assert outputs <= set(compared)
    assert all(
        q.max_abs == 0.0 and q.scale > 1e-300 for q in compared.values() if q.name in outputs
    )


def test_an_engine_without_wear_is_compared_on_the_mechanics(tmp_path: Path) -> None:
    report = _check(_engine(tmp_path, EXAMPLE, "--no-wear"), _case(PAIR), tmp_path)
    assert report.passed, report.failure_message()
    assert report.mechanics_only == "refmodel writes no wear quantities (--describe)"
    assert {q.name for q in report.quantities} == {"x", "v", "omega"}
    sent = json.loads((tmp_path / "run" / CASE_FILE).read_text())["case"]
    assert sent["contact"]["tangential"] == "history"  # the mechanics case was sent


def test_the_dialect_decides_the_reference(tmp_path: Path) -> None:
    """An oblique pair, where the dialects differ (the lever of the slip velocity, the
    cap): a check that ran the reference in the liggghts dialect would see the example's
    lammps-dialect samples differ by 6e-2 of the largest spin, 1e-2 of the largest
    speed (measured), far beyond the check's tolerance; in the engine's dialect they are
    the same run, read back bit for bit."""
    from refmodel.integrate.runner import run_case

    case = _case("oblique_pp_30")
    liggghts = run_case(case).samples.omega
    lammps = run_case(with_changes(case, contact={"dialect": "lammps"})).samples.omega
    spin = float(np.max(np.abs(liggghts)))
    assert float(np.max(np.abs(np.subtract(liggghts, lammps)))) > 1e-2 * spin  # 6.0e-2
    engine = _engine(tmp_path, EXAMPLE, "--dialect", "lammps")
    report = _check(engine, case, tmp_path)
    assert report.passed, report.failure_message()
    assert {"x", "v", "omega", "attrition"} <= {q.name for q in report.quantities}
    assert all(q.max_abs == 0.0 for q in report.quantities), report.quantities
    sent = json.loads((tmp_path / "run" / CASE_FILE).read_text())["case"]
    assert sent["contact"]["dialect"] == "lammps"


@pytest.mark.liggghts
def test_stock_liggghts_through_the_protocol(liggghts: str, tmp_path: Path) -> None:
    """The protocol with another code behind it: LIGGGHTS, not the reference, writes the
    samples, and its mechanics agree with the reference as in the LIGGGHTS engine."""
    engine = _engine(tmp_path, LIGGGHTS_ADAPTER, env=f"export LIGGGHTS={shlex.quote(liggghts)}\n")
    case = _case("chung_ooi_4_alumina_oblique")
    report = _check(engine, case, tmp_path)
    assert report.passed, report.failure_message()
    assert report.mechanics_only == "liggghts writes no wear quantities (--describe)"
    assert {q.name for q in report.quantities} == {"x", "v", "omega"}
    assert all(q.max_rel <= tolerance(case, q.name) for q in report.quantities)
    assert (tmp_path / "run" / "liggghts" / "log.liggghts").is_file()


# -- broken engines ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("defect", "error"),
    [
        ("drop-column", "samples.csv: no column omegaz (required)"),
        ("drop-step", "samples.csv has 50 of the reference's 51 sample steps (missing: step 500)"),
        ("nan", "samples.csv line 2 (step 0, id 1), column vx: nan is not finite"),
        ("no-samples", "no samples.csv in the run folder"),
        ("exit-3", "failed (exit status 3)"),
    ],
)
def test_a_broken_engine_fails_saying_what_is_wrong(
    defect: str, error: str, tmp_path: Path
) -> None:
    engine = _engine(tmp_path, BROKEN, defect)
    report = _check(engine, _case(WALL), tmp_path)
    assert report.failed and not report.quantities
    if defect == "exit-3":  # stderr's last lines go with it
        assert report.error == f"{engine} {error}:"
        assert report.log_lines == ["broken_engine: the solver diverged at step 17"]
    else:
        assert report.error == f"{engine}: {error}"


def test_a_perturbed_value_fails_naming_the_quantity(tmp_path: Path) -> None:
    report = _check(_engine(tmp_path, BROKEN, "perturb"), _case(WALL), tmp_path)
    assert report.failed and report.error is None
    assert [q.name for q in report.quantities if not q.passed] == ["v"]
    v = next(q for q in report.quantities if q.name == "v")
    assert v.max_rel == pytest.approx(1e-6, rel=1e-9)  # at the step of the largest speed
    assert report.failure_message().startswith("v: relative error 1e-06 at step")


@pytest.mark.parametrize(
    ("defect", "error"),
    [
        (
            "describe-not-json",
            "--describe: printed 'refmodel example-1 (liggghts dialect, "
            "wear)', not JSON (Expecting value, char 0)",
        ),
        (
            "describe-no-dialect",
            "--describe: no field dialect (fields: name, version, dialect, wear)",
        ),
    ],
)
def test_a_bad_description_is_refused_before_any_run(
    defect: str, error: str, tmp_path: Path
) -> None:
    engine = _engine(tmp_path, BROKEN, defect)
    result = runner.invoke(app, ["check", str(CASES / f"{WALL}.toml"), "--engine", engine])
    assert result.exit_code == 2, result.output
    assert error in _text(result.output)


@pytest.mark.parametrize(
    ("text", "error"),
    [
        ("", "printed nothing, not a JSON object"),
        ("[1]", "printed a JSON list, not an object"),
        ('{"name": "a", "version": "1", "dialect": "liggghts"}', "no field wear"),
        (
            '{"name": "a", "version": "1", "dialect": "liggghts", "wear": true, "x": 1}',
            "unknown field x",
        ),
        (
            '{"name": "a", "version": "1", "dialect": "liggghts", "wear": "yes"}',
            "wear: 'yes' is not a boolean",
        ),
        (
            '{"name": "a", "version": 1, "dialect": "liggghts", "wear": true}',
            "version: 1 is not a string",
        ),
        (
            '{"name": "", "version": "1", "dialect": "liggghts", "wear": true}',
            "name: '' is not 1 to 80 printable characters",
        ),
        (
            '{"name": "a", "version": "1", "dialect": "yade", "wear": true}',
            "dialect: 'yade' is not one of liggghts, lammps",
        ),
        *(
            (
                '{"name": "a", "version": "1", "dialect": "liggghts", "wear": true, '
                f'"protocol": {bad}}}',
                f"protocol: {shown} is not a protocol version the harness speaks: 1, 2",
            )
            for bad, shown in (("3", "3"), ('"2"', "'2'"), ("2.0", "2.0"), ("true", "True"))
        ),
    ],
)
def test_descriptions_are_validated(text: str, error: str) -> None:
    with pytest.raises(ValueError, match="^" + error.replace("[", r"\[")):
        parse_description(text)


def test_a_sound_description(tmp_path: Path) -> None:
    described = production_engine(_engine(tmp_path, EXAMPLE)).description
    assert (described.name, described.dialect, described.wear) == ("refmodel", "liggghts", True)
    assert described.protocol == 2
    old = '{"name": "a", "version": "1", "dialect": "liggghts", "wear": true}'
    assert parse_description(old).protocol == 1  # a description of protocol 1 is one


# -- "not runnable" (protocol 2) ------------------------------------------------------------

CRADLE = "newtons_cradle"  # 6 bodies: the example with --max-bodies 2 refuses it


def test_a_refused_case_is_listed_as_not_runnable_with_the_reason(tmp_path: Path) -> None:
    report = tmp_path / "report"
    engine = _engine(tmp_path, EXAMPLE, "--max-bodies", "2")
    paths = [str(CASES / f"{n}.toml") for n in (CRADLE, PAIR)]
    result = runner.invoke(app, ["check", *paths, "--engine", engine, "--report", str(report)])
    assert result.exit_code == 0, result.output  # not runnable is not failed
    reason = "6 bodies; this engine runs at most 2"
    text = _text(result.output)
    assert f"{CRADLE}: not runnable in {engine}: {reason}" in text
    assert "1 of 1 cases pass, 1 not runnable in" in text
    data = json.loads((report / "report.json").read_text())
    assert data["not_runnable"] == [{"case": CRADLE, "engine": engine, "reason": reason}]
    (cradle,) = [r for r in data["reports"] if r["case"] == CRADLE]
    assert cradle["not_runnable"] == reason and not cradle["passed"] and not cradle["quantities"]
    assert (
        f"- `{CRADLE}`: not runnable in `{engine}`: {reason}" in (report / "report.md").read_text()
    )
    assert "<skipped" in (report / "junit.xml").read_text()
    run = report / "runs" / CRADLE
    assert sorted(p.name for p in run.iterdir()) == [CASE_FILE, REFUSAL_FILE]


def test_a_refused_case_beside_a_failed_one_exits_as_a_failure(tmp_path: Path) -> None:
    engine = _engine(tmp_path, BROKEN, "exit-3")
    paths = [str(CASES / f"{n}.toml") for n in (PAIR,)]
    failed = runner.invoke(app, ["check", *paths, "--engine", engine])
    assert failed.exit_code == 1, failed.output  # as before: a failure is a failure
    refusing = _engine(tmp_path, EXAMPLE, "--max-bodies", "1")
    refused = runner.invoke(app, ["check", *paths, "--engine", refusing])
    assert refused.exit_code == 0, refused.output
    assert "0 of 0 cases pass, 1 not runnable" in _text(refused.output)


@pytest.mark.parametrize(
    ("engine", "error"),
    [
        (
            (BROKEN, "refuse-empty"),
            "not_runnable.txt: not one line of 1 to 300 printable characters (the reason "
            "the case is not runnable)",
        ),
        ((BROKEN, "refuse-and-run"), "both not_runnable.txt and samples.csv: refuse or run"),
        (
            (EXAMPLE, "--max-bodies", "1", "--protocol", "1"),
            "not_runnable.txt needs protocol 2 (its --describe says 1)",
        ),
    ],
)
def test_a_malformed_refusal_is_a_failure(
    engine: tuple[Path, ...], error: str, tmp_path: Path
) -> None:
    name = _engine(tmp_path, *engine)
    report = _check(name, _case(PAIR), tmp_path)
    assert report.failed and report.not_runnable is None
    assert report.error == f"{name}: {error}"


def test_engine_names_and_binaries(tmp_path: Path) -> None:
    case = str(CASES / f"{WALL}.toml")
    for engine, error in (
        (
            "exec:no-such-program",
            "--engine: 'exec:no-such-program': no-such-program is not "
            "an executable on PATH nor a path",
        ),
        ("exec:", "--engine: 'exec:': no program named (exec:PROGRAM)"),
    ):
        result = runner.invoke(app, ["check", case, "--engine", engine])
        assert result.exit_code == 2 and error in _text(result.output), result.output
    engine = _engine(tmp_path, EXAMPLE)
    result = runner.invoke(app, ["check", case, "--engine", engine, "--binary", "/bin/sh"])
    assert result.exit_code == 2 and "names its program; no --binary" in _text(result.output)


def _alive(pid: int) -> bool:
    status = Path(f"/proc/{pid}/status")
    try:
        return "State:\tZ" not in status.read_text()
    except FileNotFoundError:
        return False


def test_a_program_that_hangs_times_out_with_what_it_started(tmp_path: Path) -> None:
    program = tmp_path / "hangs"
    described = json.dumps(reference_engine.description(True, "liggghts"))
    program.write_text(  # no exec: sleep is the shell's child, as a wrapper's program is
        f'#!/bin/sh\n[ "$1" = --describe ] && echo {shlex.quote(described)} && exit 0\n'
        "sleep 30 & echo $! > sleep.pid; wait\n"
    )
    program.chmod(0o755)
    engine = f"exec:{program}"
    report = check_case(
        _case(WALL), production_engine(engine), str(program), tmp_path / "run", timeout_s=1.0
    )
    assert report.failed and report.error == f"{engine} timed out after 1 s"
    assert not _alive(int((tmp_path / "run" / "sleep.pid").read_text()))


# -- the samples.csv validator -------------------------------------------------------------


@pytest.fixture(scope="module")
def pair_samples(tmp_path_factory: pytest.TempPathFactory) -> tuple[Case, str]:
    """The pair case and the example's samples.csv of it (run in this process)."""
    case = _case(PAIR, 40)
    run = tmp_path_factory.mktemp("pair")
    (run / CASE_FILE).write_text(case_json(case))
    reference_engine.run(run / CASE_FILE, run, wear=True)
    return case, (run / SAMPLES_FILE).read_text()


def _read(case: Case, text: str, tmp_path: Path) -> list[Frame]:
    path = tmp_path / SAMPLES_FILE
    path.write_text(text)
    return read_samples(path, case, compared_columns(case, wear=True))


Edit = Callable[[list[str]], list[str]]


def _set(line: int, column: str, value: str) -> Edit:
    def edit(lines: list[str]) -> list[str]:
        k = lines[0].split(",").index(column)
        fields = lines[line - 1].split(",")
        fields[k] = value
        return [*lines[: line - 1], ",".join(fields), *lines[line:]]

    return edit


def _drop_column(column: str) -> Edit:
    def edit(lines: list[str]) -> list[str]:
        k = lines[0].split(",").index(column)
        return [",".join(f for n, f in enumerate(x.split(",")) if n != k) for x in lines]

    return edit


@pytest.mark.parametrize(
    ("edit", "error"),
    [
        (lambda lines: [], "samples.csv is empty: no header row"),
        (
            lambda lines: [lines[0] + ",foo", *(x + ",1" for x in lines[1:])],
            "samples.csv: unknown column 'foo' (known: step, id, x",
        ),
        (
            lambda lines: [lines[0] + ",x", *(x + ",1" for x in lines[1:])],
            "samples.csv: column 'x' twice in the header",
        ),
        (
            _drop_column("attrition"),
            "samples.csv: no column attrition, which the comparison of this case needs",
        ),
        (_set(3, "vy", "abc"), "samples.csv line 3, column vy: 'abc' is not a number"),
        (
            _set(4, "attrition", "-inf"),
            "samples.csv line 4 (step 10, id 1), column attrition: -inf is not finite",
        ),
        (_set(2, "step", "0.5"), "samples.csv line 2, column step: '0.5' is not an integer"),
        (_set(3, "id", "3"), "samples.csv line 3: id 3 is not one of the bodies' ids 1..2"),
        (_set(3, "id", "1"), "samples.csv line 3: step 0, id 1 again (first on line 2)"),
        (
            lambda lines: [x for n, x in enumerate(lines) if n != 4],
            "samples.csv: step 10 has no row for id 2",
        ),
        (
            lambda lines: [*lines[:2], lines[2].rsplit(",", 1)[0], *lines[3:]],
            "samples.csv line 3: 16 fields, the header has 17",
        ),
    ],
)
def test_samples_csv_defects(
    edit: Edit, error: str, pair_samples: tuple[Case, str], tmp_path: Path
) -> None:
    case, text = pair_samples
    with pytest.raises(EngineError) as caught:
        _read(case, "\n".join(edit(text.splitlines())) + "\n", tmp_path)
    assert str(caught.value).startswith(error), str(caught.value)


def test_samples_csv_rows_in_any_order(pair_samples: tuple[Case, str], tmp_path: Path) -> None:
    case, text = pair_samples
    lines = text.splitlines()
    ordered = _read(case, text, tmp_path)
    shuffled = _read(case, "\n".join([lines[0], *reversed(lines[1:])]), tmp_path)
    assert [f.step for f in ordered] == sample_steps(case)
    for a, b in zip(ordered, shuffled, strict=True):
        assert a.step == b.step
        for name, values in a.columns.items():
            assert (values == b.columns[name]).all(), name


def test_a_run_folder_is_emptied_only_if_a_run_left_it(tmp_path: Path) -> None:
    done = tmp_path / "done"
    done.mkdir()
    for name in (CASE_FILE, SAMPLES_FILE, "log"):
        (done / name).write_text("x")
    prepare_run_folder(done)
    assert done.is_dir() and not any(done.iterdir())
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    with pytest.raises(EngineError, match="holds files of another run"):
        prepare_run_folder(other)
    assert (other / "notes.txt").read_text() == "mine"
