"""``attrition check``: LIGGGHTS against the reference through the command line."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from conftest import BUNDLED, CASES, planted_engine, variant
from typer.testing import CliRunner

from attrition.cli import app

pytestmark = pytest.mark.liggghts

runner = CliRunner()
SMALL = ("oblique_pp_30", "normal_pw", "newtons_cradle")


def _paths(*names: str) -> list[str]:
    return [str(CASES / f"{n}.toml") for n in names]


def _text(output: str) -> str:
    """The output with rich's line wrapping undone."""
    return " ".join(output.split())


def _fake_liggghts(tmp_path: Path) -> Path:
    fake = tmp_path / "fake-liggghts"
    fake.write_text("#!/bin/sh\necho 'ERROR: boom'\nexit 1\n")
    fake.chmod(0o755)
    return fake


def test_small_cases_pass_with_the_add_on(liggghts_attrition: str, tmp_path: Path) -> None:
    report = tmp_path / "report"
    args = ["check", *_paths(*SMALL), "--liggghts", liggghts_attrition, "--report", str(report)]
    result = runner.invoke(app, [*args, "--jobs", "2"])
    assert result.exit_code == 0, result.output
    assert "3 of 3 cases pass" in _text(result.output)
    for name in ("report.json", "report.md", "junit.xml", *(f"{n}.png" for n in SMALL)):
        assert (report / name).is_file(), name
    data = json.loads((report / "report.json").read_text())
    assert data["passed"] is True and data["cases"] == 3
    by_case = {r["case"]: r for r in data["reports"]}
    assert list(by_case) == list(SMALL)
    assert by_case["newtons_cradle"]["shortened_to"] == 4000
    assert by_case["oblique_pp_30"]["shortened_to"] is None
    for r in data["reports"]:
        assert r["engine"] == "liggghts-attrition" and r["mechanics_only"] is None
        names = {q["name"] for q in r["quantities"]}
        assert {"x", "v", "omega", "attrition", "attritionFlux"} <= names
    suite = ET.parse(report / "junit.xml").getroot()
    assert suite.tag == "testsuite" and suite.get("failures") == "0"
    assert [c.get("name") for c in suite.iter("testcase")] == list(SMALL)
    assert "oblique_pp_30" in (report / "report.md").read_text()


def test_stock_engine_checks_the_mechanics(liggghts: str, tmp_path: Path) -> None:
    report = tmp_path / "report"
    result = runner.invoke(
        app,
        [
            "check",
            *_paths("oblique_pw_45"),
            "--engine",
            "liggghts",
            "--liggghts",
            liggghts,
            "--report",
            str(report),
        ],
    )
    assert result.exit_code == 0, result.output
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["passed"] and r["engine"] == "liggghts" and r["mechanics_only"]
    assert {q["name"] for q in r["quantities"]} == {"x", "v", "omega"}
    assert (report / "oblique_pw_45.png").is_file()


def test_stock_binary_for_the_add_on_engine_falls_back(liggghts: str) -> None:
    result = runner.invoke(app, ["check", *_paths("normal_pw"), "--liggghts", liggghts])
    assert result.exit_code == 0, result.output
    assert "only the mechanics can be checked" in _text(result.output)


def test_a_too_tight_tolerance_fails_and_names_the_quantity(
    liggghts_attrition: str, tmp_path: Path
) -> None:
    # attrition of this case differs from the reference's by round-off (about 1e-14)
    text = (CASES / "species_mass_size.toml").read_text()
    case = tmp_path / "species_mass_size.toml"
    case.write_text(text + "\n[check]\nattrition = 1e-30\n")
    report = tmp_path / "report"
    result = runner.invoke(
        app, ["check", str(case), "--liggghts", liggghts_attrition, "--report", str(report)]
    )
    assert result.exit_code == 1, result.output
    assert "attrition: relative error" in _text(result.output)
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    failed = [q["name"] for q in r["quantities"] if not q["passed"]]
    assert failed == ["attrition"]
    (testcase,) = ET.parse(report / "junit.xml").getroot().iter("testcase")
    failure = testcase.find("failure")
    assert failure is not None and "attrition" in failure.get("message", "")


def test_a_liggghts_failure_is_a_failed_case(tmp_path: Path) -> None:
    report = tmp_path / "report"
    result = runner.invoke(
        app,
        [
            "check",
            *_paths("normal_pw"),
            "--liggghts",
            str(_fake_liggghts(tmp_path)),
            "--report",
            str(report),
        ],
    )
    assert result.exit_code == 1, result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert "Traceback" not in _text(result.output)
    assert "only the mechanics can be checked" in _text(result.output)
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert not r["passed"] and "ERROR: boom" in r["log_lines"]
    assert "ERROR: boom" in (report / "report.md").read_text()
    (testcase,) = ET.parse(report / "junit.xml").getroot().iter("testcase")
    assert testcase.find("failure") is not None


def test_shards_partition_the_cases(tmp_path: Path) -> None:
    # the failing fake binary makes each case cheap; only the selection matters here
    fake = str(_fake_liggghts(tmp_path))
    seen: list[str] = []
    for k in (1, 2, 3):
        report = tmp_path / f"shard{k}"
        result = runner.invoke(
            app,
            [
                "check",
                "--shard",
                f"{k}/3",
                "--liggghts",
                fake,
                "--report",
                str(report),
                "--jobs",
                "1",
            ],
        )
        assert result.exit_code == 1, result.output
        seen += [r["case"] for r in json.loads((report / "report.json").read_text())["reports"]]
    assert sorted(seen) == BUNDLED and len(seen) == len(set(seen))


@pytest.mark.parametrize("engine", ["reference", "ref", "yade"])
def test_check_takes_only_a_production_engine(engine: str) -> None:
    result = runner.invoke(app, ["check", *_paths("normal_pw"), "--engine", engine])
    assert result.exit_code == 2, result.output
    assert "liggghts-attrition" in _text(result.output)


@pytest.mark.parametrize("shard", ["0/3", "4/3", "2", "a/b"])
def test_bad_shards_are_refused(shard: str) -> None:
    result = runner.invoke(app, ["check", "--shard", shard])
    assert result.exit_code == 2, result.output


def test_unknown_check_keys_are_refused(tmp_path: Path) -> None:
    text = (CASES / "normal_pw.toml").read_text()
    case = tmp_path / "normal_pw.toml"
    case.write_text(text + "\n[check]\natrition = 1e-6\n")
    result = runner.invoke(app, ["check", str(case)])
    assert result.exit_code == 2, result.output
    assert "check: unknown quantity 'atrition'" in _text(result.output)
    case.write_text(text + "\n[check]\nattrition = -1.0\n")
    result = runner.invoke(app, ["check", str(case)])
    assert result.exit_code == 2 and "check.attrition" in _text(result.output)


def _planted_liggghts(tmp_path: Path, real: str, prop: str) -> Path:
    """A wrapper of the add-on that first doubles every ``prop`` (a wear severity) in
    the ``fix ... property/global PROP peratomtypepair N v1 v2 ...`` line of the input
    script it is given (``-in FILE``), then runs the real add-on with the same arguments."""
    return planted_engine(
        tmp_path / f"planted-{prop}",
        real,
        f'len(words) > 6 and words[0] == "fix" '
        f'and words[3:6] == ["property/global", "{prop}", "peratomtypepair"]',
        '" ".join(words[:7] + [repr(2 * float(w)) for w in words[7:]])',
    )


@pytest.mark.parametrize(
    ("case", "prop", "planted"),
    [
        ("normal_pw", "erosiveWearSeverity", "4e-07"),  # 1-2 pair: 2e-7 doubled
        ("slide_to_roll", "abrasiveWearSeverity", "0.002"),
    ],
)
def test_a_planted_severity_error_fails_and_names_attrition(
    liggghts_attrition: str, tmp_path: Path, case: str, prop: str, planted: str
) -> None:
    wrapper = _planted_liggghts(tmp_path, liggghts_attrition, prop)
    report = tmp_path / "report"
    result = runner.invoke(
        app, ["check", *_paths(case), "--liggghts", str(wrapper), "--report", str(report)]
    )
    assert result.exit_code == 1, result.output
    # the wrapper really edited the script the harness wrote
    script = (report / "runs" / case / "in.liggghts").read_text()
    (line,) = [ln for ln in script.splitlines() if f" {prop} peratomtypepair " in ln]
    assert planted in line.split(), line
    data = json.loads((report / "report.json").read_text())
    assert data["passed"] is False and data["failed"] == [case]
    (r,) = data["reports"]
    assert r["engine"] == "liggghts-attrition" and r["mechanics_only"] is None
    assert r["error"] is None
    failed = {q["name"] for q in r["quantities"] if not q["passed"]}
    # erosion and abrasion do not feed back into the mechanics: only wear is off
    assert "attrition" in failed
    assert failed <= {"attrition", "attritionFlux", "attrition_erosive", "attrition_abrasive"}
    assert not failed & {"x", "v", "omega"}
    separate = "attrition_erosive" if prop.startswith("erosive") else "attrition_abrasive"
    assert separate in failed
    assert f"FAIL {case}: attrition" in _text(result.output)
    (testcase,) = ET.parse(report / "junit.xml").getroot().iter("testcase")
    failure = testcase.find("failure")
    assert failure is not None and failure.get("message", "").startswith("attrition")


def test_wall_times_are_reported(liggghts_attrition: str, tmp_path: Path) -> None:
    report = tmp_path / "report"
    result = runner.invoke(
        app,
        ["check", *_paths("normal_pw"), "--liggghts", liggghts_attrition, "--report", str(report)],
    )
    assert result.exit_code == 0, result.output
    assert "wall time (s)" in result.output
    data = json.loads((report / "report.json").read_text())
    (r,) = data["reports"]
    assert 0 < r["engine_s"] < r["elapsed_s"] and 0 < r["reference_s"] < r["elapsed_s"]
    assert r["time_ratio"] == pytest.approx(r["engine_s"] / r["reference_s"])
    timing = data["timing"]
    assert timing["engine_s"] == pytest.approx(r["engine_s"])
    assert timing["reference_s"] == pytest.approx(r["reference_s"])
    assert "engine / reference" in (report / "report.md").read_text()


def _variant_file(tmp_path: Path, name: str, new_name: str, edit: dict[str, str]) -> Path:
    """Bundled case ``name`` saved as ``new_name``.toml with lines replaced (``edit``:
    old line -> new line, each found exactly once)."""
    text = (CASES / f"{name}.toml").read_text()
    for old, new in {f'name = "{name}"': f'name = "{new_name}"', **edit}.items():
        assert text.count(old + "\n") == 1, old
        text = text.replace(old + "\n", new + "\n")
    path = tmp_path / f"{new_name}.toml"
    path.write_text(text)
    return path


def test_a_soft_case_runs_in_the_reference_and_is_not_runnable_in_liggghts(
    liggghts: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """youngsModulus = 1e6 Pa, below LIGGGHTS' floor of 5e6 Pa: a scene the model
    computes; check lists it as not runnable in each LIGGGHTS engine, with the reason,
    and does not count it as failed."""
    soft = _variant_file(
        tmp_path, "normal_pw", "normal_pw_soft", {"youngsModulus = 5.0e6": "youngsModulus = 1.0e6"}
    )
    res = runner.invoke(app, ["run", str(soft), "--out", str(tmp_path / "run"), "--quiet"])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["particles"][0]["attrition"] > 0.0  # it hit the wall and eroded
    reason = "materials.1.youngsModulus = 1e+06 Pa is below LIGGGHTS' minimum 5e+06 Pa"
    for engine, binary, others in (
        ("liggghts-attrition", liggghts_attrition, ["normal_pw"]),
        ("liggghts", liggghts, []),
    ):
        report = tmp_path / f"report-{engine}"
        result = runner.invoke(
            app,
            [
                "check",
                str(soft),
                *_paths(*others),
                "--engine",
                engine,
                "--liggghts",
                binary,
                "--report",
                str(report),
            ],
        )
        assert result.exit_code == 0, result.output
        text = _text(result.output)
        assert f"normal_pw_soft: not runnable in {engine}: {reason}" in text
        assert f"{len(others)} of {len(others)} cases pass, 1 not runnable in {engine}" in text
        data = json.loads((report / "report.json").read_text())
        assert data["passed"] is True and data["failed"] == []
        assert data["not_runnable"] == [
            {"case": "normal_pw_soft", "engine": engine, "reason": reason}
        ]
        by_case = {r["case"]: r for r in data["reports"]}
        assert by_case["normal_pw_soft"]["quantities"] == []  # nothing ran
        suite = ET.parse(report / "junit.xml").getroot()
        assert suite.get("failures") == "0" and suite.get("skipped") == "1"
        (case,) = [c for c in suite.iter("testcase") if c.get("name") == "normal_pw_soft"]
        skipped = case.find("skipped")
        assert skipped is not None and reason in skipped.get("message", "")
        md = (report / "report.md").read_text()
        assert f"- `normal_pw_soft`: not runnable in `{engine}`: {reason}" in md
        assert not (report / "normal_pw_soft.png").exists()


@pytest.mark.parametrize("engine", ["liggghts-attrition", "liggghts"])
def test_the_last_sample_is_compared_when_output_every_does_not_divide_the_steps(
    engine: str, liggghts: str, liggghts_attrition: str, tmp_path: Path
) -> None:
    """3000 steps sampled every 7: the reference records step 3000 too, and so must the
    LIGGGHTS run (a second dump), in one `run` command."""
    case = _variant_file(
        tmp_path, "normal_pw", "normal_pw_7", {"output_every = 50": "output_every = 7"}
    )
    binary = liggghts_attrition if engine == "liggghts-attrition" else liggghts
    report = tmp_path / "report"
    result = runner.invoke(
        app, ["check", str(case), "--engine", engine, "--liggghts", binary, "--report", str(report)]
    )
    assert result.exit_code == 0, result.output
    (r,) = json.loads((report / "report.json").read_text())["reports"]
    assert r["passed"] and r["error"] is None
    assert r["samples"] == 3000 // 7 + 2  # step 0, every 7th, and step 3000
    script = (report / "runs" / "normal_pw_7" / "in.liggghts").read_text().splitlines()
    assert sum(line.startswith("run ") for line in script) == 1
    assert any(line.startswith("dump last all custom 3000 ") for line in script)


def test_liggghts_is_compared_in_its_own_dialect(liggghts_attrition: str, tmp_path: Path) -> None:
    """A case that names the lammps dialect still runs LIGGGHTS' physics in LIGGGHTS; the
    reference it is compared with computes LIGGGHTS' dialect (the lammps one differs by
    percents on this oblique impact), so the check passes."""
    from harness.check.compare import check_case
    from harness.engines.liggghts.engine import LIGGGHTS_ATTRITION
    from harness.engines.registry import production_engine

    case = variant("oblique_pp_30", **{"contact.dialect": "lammps"})
    report = check_case(case, production_engine(LIGGGHTS_ATTRITION), liggghts_attrition, tmp_path)
    assert report.passed, report.failure_message()
