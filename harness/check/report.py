"""The files of a cross-check: report.json, report.md, junit.xml and one PNG a case.

Each case's warnings (harness.check.compare.CaseReport.warnings: code, particle, step,
message and source) are in report.json, and in report.md on the case's line (their
codes) and in its notes.

A case not runnable in the engine is listed with the reason: in report.json under
``not_runnable``, in report.md in a section of its own, in junit.xml as skipped; it
has no PNG, and it is neither passed nor failed."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from harness.check.compare import CaseReport


def ratio(num: float, den: float) -> str:
    """``num / den`` to 3 digits, ``n/a`` if ``den`` is not positive."""
    return f"{num / den:.3g}" if den > 0 else "n/a"


def timing_totals(reports: Sequence[CaseReport]) -> dict[str, float | None]:
    """Summed wall times (s) of the engine's runs, the reference runs and the checks,
    and engine / reference (None if no reference ran)."""
    lig = sum(r.engine_s for r in reports)
    ref = sum(r.reference_s for r in reports)
    return {
        "engine_s": lig,
        "reference_s": ref,
        "elapsed_s": sum(r.elapsed_s for r in reports),
        "time_ratio": lig / ref if ref > 0 else None,
    }


def timing_markdown(reports: Sequence[CaseReport]) -> list[str]:
    """The per-case wall-time table (markdown lines), with a totals row."""
    lines = [
        "| case | bodies | steps | engine s | reference s | engine / reference |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    lines += [
        f"| {r.case} | {r.bodies} | {r.steps} | {r.engine_s:.2f} | {r.reference_s:.2f} | "
        f"{ratio(r.engine_s, r.reference_s)} |"
        for r in reports
    ]
    t = timing_totals(reports)
    lig, ref = float(t["engine_s"] or 0.0), float(t["reference_s"] or 0.0)
    lines.append(f"| **total** | | | {lig:.2f} | {ref:.2f} | {ratio(lig, ref)} |")
    return lines


def _ran(reports: Sequence[CaseReport]) -> list[CaseReport]:
    return [r for r in reports if r.not_runnable is None]


def report_json(reports: Sequence[CaseReport]) -> str:
    data = {
        "passed": not any(r.failed for r in reports),
        "cases": len(reports),
        "failed": [r.case for r in reports if r.failed],
        "not_runnable": [
            {"case": r.case, "engine": r.engine, "reason": r.not_runnable}
            for r in reports
            if r.not_runnable is not None
        ],
        "timing": timing_totals(_ran(reports)),
        "reports": [r.to_dict() for r in reports],
    }
    return json.dumps(data, indent=2) + "\n"


def report_markdown(reports: Sequence[CaseReport]) -> str:
    ran = _ran(reports)
    failed = [r.case for r in reports if r.failed]
    skipped = [r for r in reports if r.not_runnable is not None]
    lines = [
        f"# Cross-check: {', '.join(sorted({r.engine for r in reports}))} against the reference",
        "",
        f"{len(ran) - len(failed)} of {len(ran)} cases pass"
        + (f"; failed: {', '.join(failed)}" if failed else ".")
        + (f" {len(skipped)} not runnable in the engine (below)." if skipped else ""),
        "",
        "## Wall time",
        "",
        *timing_markdown(ran),
        "",
    ]
    if skipped:
        lines += ["## Not runnable", ""]
        lines += [f"- `{r.case}`: not runnable in `{r.engine}`: {r.not_runnable}" for r in skipped]
        lines.append("")
    for r in ran:
        lines += [f"## {r.case}: {r.status_line()}", ""]
        notes = [
            f"engine `{r.engine}` ({r.binary}), np {r.np}, {r.bodies} bodies, "
            f"{r.steps} steps, {r.samples} samples compared, {r.elapsed_s:.1f} s",
            f"wall time: {r.engine} {r.engine_s:.2f} s, reference {r.reference_s:.2f} s "
            f"(ratio {ratio(r.engine_s, r.reference_s)})",
            *r.run_notes(),
            *(
                f"warning `{w['code']}` ({w['source']}"
                + ("" if w["step"] is None else f", step {w['step']}")
                + ("" if w["particle"] is None else f", particle {w['particle']}")
                + f"): {w['message']}"
                for w in r.warnings
            ),
        ]
        lines += [f"- {n}" for n in notes] + [""]
        if r.error is not None:
            lines += [f"**{r.error}**", ""]
            if r.log_lines:
                lines += ["```", *r.log_lines, "```", ""]
        if r.quantities:
            lines += [
                "| quantity | max abs error | max rel error | scale | tolerance | worst step | |",
                "|---|---:|---:|---:|---:|---:|---|",
            ]
            lines += [
                f"| {q.name} | {q.max_abs:.3g} | {q.max_rel:.3g} | {q.scale:.3g} | "
                f"{q.tolerance:.3g} | {q.worst_step} | {'pass' if q.passed else 'FAIL'} |"
                for q in r.quantities
            ]
            lines.append("")
    return "\n".join(lines)


def report_junit(reports: Sequence[CaseReport]) -> str:
    suite = ET.Element(
        "testsuite",
        name="attrition check",
        tests=str(len(reports)),
        failures=str(sum(r.failed for r in reports)),
        errors="0",
        skipped=str(sum(r.not_runnable is not None for r in reports)),
        time=f"{sum(r.elapsed_s for r in reports):.3f}",
    )
    for r in reports:
        case = ET.SubElement(
            suite, "testcase", classname=f"check.{r.engine}", name=r.case, time=f"{r.elapsed_s:.3f}"
        )
        if r.not_runnable is not None:
            ET.SubElement(case, "skipped", message=r.failure_message())
        elif not r.passed:
            failure = ET.SubElement(case, "failure", message=r.failure_message())
            failure.text = "\n".join([r.failure_message(), *r.log_lines])
    return ET.tostring(suite, encoding="unicode", xml_declaration=True) + "\n"


def plot_case(r: CaseReport) -> bytes:
    """PNG of the reference and the engine against time (or a note if nothing ran)."""
    # lazily, for start-up time: no plotting library at import
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    if r.series is not None and r.series.time:
        t = [v * 1e3 for v in r.series.time]
        ax.plot(t, r.series.reference, "-", lw=2.5, alpha=0.6, label="reference (refmodel)")
        ax.plot(t, r.series.engine, "k--", lw=1, label=r.engine)
        ax.set_xlabel("time (ms)")
        ax.set_ylabel(r.series.label)
        ax.legend(fontsize="small")
        ax.grid(True, alpha=0.3)
    else:
        ax.text(0.5, 0.5, r.failure_message(), ha="center", va="center", wrap=True)
        ax.set_axis_off()
    ax.set_title(f"{r.case}: {r.status}")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_report(reports: Sequence[CaseReport], out_dir: str | Path) -> dict[str, Path]:
    """Write the report files into ``out_dir`` (created); return their paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = {
        "json": out / "report.json",
        "markdown": out / "report.md",
        "junit": out / "junit.xml",
    }
    files["json"].write_text(report_json(reports), encoding="utf-8")
    files["markdown"].write_text(report_markdown(reports), encoding="utf-8")
    files["junit"].write_text(report_junit(reports), encoding="utf-8")
    for r in _ran(reports):
        path = out / f"{r.case}.png"
        path.write_bytes(plot_case(r))
        files[r.case] = path
    return files
