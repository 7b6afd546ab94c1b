"""The report of ``attrition codes`` (harness.codes): tables for the terminal and in
markdown, and JSON, of a case's differences and their attribution by switch and of a
sweep's differences over its members; and the files written, with the PNGs that
harness.codes.plots draws.

Files in the output folder: ``codes.md``, ``codes.json`` and ``<case>.png`` for cases;
``<sweep>.md``, ``<sweep>.json``, ``<sweep>_values.png`` and ``<sweep>_attribution.png``
for a sweep. Relative differences are of LIGGGHTS' value, in per cent.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.codes.plots import case_plot, sweep_plots
from harness.codes.runs import (
    DIALECT_TOLERANCE,
    LAMMPS_ENGINE,
    LIGGGHTS_ATTRITION,
    OUTCOMES,
    OWN_WEAR,
    ROUND_OFF,
    SWITCHES,
    WEAR_OUTCOMES,
    Comparison,
    as_record,
    dominant_switch,
    one_switch,
)
from harness.codes.text import CODE_LABELS, diff_text, percent_text, relative_cells, value_text
from refmodel.study.sweep.spec import Sweep
from refmodel.write import atomic_write


def _cpu() -> str:
    """The processor's model name (Linux), else the platform's word for it."""
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


@dataclass(frozen=True)
class RunInfo:
    """What produced a report: the command, when (UTC), on what machine, with which
    binaries."""

    command: str
    binaries: dict[str, str]
    date: str = field(
        default_factory=lambda: _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    )
    machine: str = field(
        default_factory=lambda: (
            f"{platform.node()}: {_cpu()}, {os.cpu_count()} cores, "
            f"{platform.system()} {platform.release()}, Python {platform.python_version()}"
        )
    )

    def record(self) -> dict[str, object]:
        return {
            "command": self.command,
            "date": self.date,
            "machine": self.machine,
            "binaries": self.binaries,
        }


# -- one case --------------------------------------------------------------------------


def _headline(c: Comparison) -> str:
    """One line: whether the reference's dialects equal the codes, and where LAMMPS'
    attrition came from."""
    worst = c.worst_dialect_error()
    verdict = "equal" if c.dialects_match else "DIFFER from"
    return (
        f"the reference's liggghts and lammps dialects {verdict} LIGGGHTS and LAMMPS "
        f"(largest difference {worst:.2g} of an outcome's scale; tolerance "
        f"{DIALECT_TOLERANCE:g})"
    )


def difference_rows(c: Comparison) -> list[list[str]]:
    """outcome, unit, LIGGGHTS, LAMMPS, LAMMPS - LIGGGHTS, relative."""
    diff = c.difference()
    rel = relative_cells(c, diff)
    lig, lam = c.values[LIGGGHTS_ATTRITION], c.values[LAMMPS_ENGINE]
    rows = []
    for q, o in OUTCOMES.items():
        mark = " *" if q in WEAR_OUTCOMES and c.attrition_from[LAMMPS_ENGINE] != OWN_WEAR else ""
        rows.append(
            [
                o.label + mark,
                o.unit,
                value_text(lig[q]),
                value_text(lam[q]),
                diff_text(diff[q]),
                rel[q],
            ]
        )
    return rows


DIFFERENCE_HEADER = ["outcome", "unit", "LIGGGHTS", "LAMMPS", "LAMMPS − LIGGGHTS", "relative"]
ATTRIBUTION_HEADER = [
    "outcome",
    *SWITCHES,
    "sum",
    "remainder",
    "whole (reference)",
    "whole (codes)",
]


def attribution_rows(c: Comparison) -> list[list[str]]:
    """outcome, each switch's relative difference alone, their sum, the remainder, the
    whole difference in the reference and between the codes (all relative)."""
    singles = {s: relative_cells(c, d) for s, d in c.switch_differences().items()}
    total, rest = relative_cells(c, c.switch_sum()), relative_cells(c, c.remainder())
    whole = relative_cells(c, c.reference_difference())
    codes = relative_cells(c, c.difference())
    return [
        [
            o.label,
            *(singles[s][q] for s in SWITCHES),
            total[q],
            rest[q],
            whole[q],
            codes[q],
        ]
        for q, o in OUTCOMES.items()
    ]


def _attrition_note(c: Comparison) -> str | None:
    borrowed = {code: why for code, why in c.attrition_from.items() if why != OWN_WEAR}
    if not borrowed:
        return None
    return "; ".join(f"*: {CODE_LABELS[code]}' attrition: {why}" for code, why in borrowed.items())


@dataclass(frozen=True)
class TableData:
    """A table for the terminal (harness/cli.py draws it): the first ``left`` columns
    align left, the others right."""

    title: str
    header: list[str]
    rows: list[list[str]]
    caption: str | None = None
    left: int = 1


def case_tables(c: Comparison) -> list[TableData]:
    """The terminal tables of one comparison: the differences; then, one row a switch,
    its relative difference alone in each outcome, their sum, the remainder and the
    whole (outcomes by their symbols, named in the caption)."""
    diff = TableData(
        f"{c.name}: LAMMPS − LIGGGHTS",
        DIFFERENCE_HEADER,
        difference_rows(c),
        _attrition_note(c),
        left=2,
    )
    symbols = ", ".join(f"{o.symbol} {o.label}" for o in OUTCOMES.values())
    columns = list(zip(*attribution_rows(c), strict=True))[1:]
    attribution = TableData(
        f"{c.name}: each switch alone, relative to LIGGGHTS",
        ["", *(o.symbol for o in OUTCOMES.values())],
        [[label, *cells] for label, cells in zip(ATTRIBUTION_HEADER[1:], columns, strict=True)],
        f"{symbols}. {_headline(c)}",
    )
    return [diff, attribution]


def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    align = ["---", *["---:"] * (len(header) - 1)]
    return [
        "| " + " | ".join(header) + " |",
        "| " + " | ".join(align) + " |",
        *("| " + " | ".join(r) + " |" for r in rows),
    ]


def _switch_legend() -> list[str]:
    """What each switch changes, as a markdown list."""
    return [
        "Each switch alone: the reference in the liggghts dialect with that switch at "
        "LAMMPS' value ("
        + ", ".join(f"`{s}={v}`" for s, v in (one_switch(s) for s in SWITCHES))
        + "), minus the liggghts dialect. *sum*: of the single switches; *remainder*: the "
        "whole (reference) less the sum, what the switches do together.",
    ]


def _case_markdown(c: Comparison) -> list[str]:
    lines = [f"## {c.name}", ""]
    if c.not_runnable is not None:
        return [*lines, f"Not compared: {c.not_runnable}.", ""]
    if c.error is not None:
        return [*lines, f"Failed: {c.error}", ""]
    lines += _md_table(DIFFERENCE_HEADER, difference_rows(c))
    note = _attrition_note(c)
    if note:
        lines += ["", note]
    lines += ["", *_md_table(ATTRIBUTION_HEADER, attribution_rows(c)), ""]
    lines += [_headline(c) + ".", ""]
    if c.round_off_only:
        lines += [
            f"No difference above round-off ({ROUND_OFF:g} of an outcome's scale), in the "
            "codes or for any switch: no plot.",
            "",
        ]
    else:
        lines += [f"![{c.name}]({c.name}.png)", ""]
    return lines


def _info_lines(info: RunInfo) -> list[str]:
    return [
        f"Command: `{info.command}`  ",
        f"Date: {info.date}  ",
        f"Machine: {info.machine}  ",
        "Binaries: " + ", ".join(f"{k} `{v}`" for k, v in info.binaries.items()),
    ]


def overview_rows(comparisons: Sequence[Comparison]) -> list[list[str]]:
    """case, then per outcome its relative difference and the switch that alone makes
    the most of it."""
    rows = []
    for c in comparisons:
        if not c.complete:
            why = c.not_runnable or c.error or "incomplete"
            rows.append([c.name, why, *[""] * (len(OUTCOMES) - 1)])
            continue
        rel = relative_cells(c, c.difference())
        cells = []
        for q in OUTCOMES:
            top = dominant_switch(c, q) if c.largest_difference(q) > ROUND_OFF else None
            cells.append(rel[q] + (f" ({top})" if top else ""))
        rows.append([c.name, *cells])
    return rows


def cases_markdown(comparisons: Sequence[Comparison], info: RunInfo) -> str:
    """codes.md: the overview, then every case's tables and plot."""
    lines = ["# LAMMPS against LIGGGHTS, case by case", "", *_info_lines(info), ""]
    lines += [
        "Relative differences (LAMMPS − LIGGGHTS) / |LIGGGHTS|, and in brackets the "
        "switch that alone makes the largest part of it:",
        "",
        *_md_table(["case", *(o.label for o in OUTCOMES.values())], overview_rows(comparisons)),
        "",
        *_switch_legend(),
        "",
    ]
    for c in comparisons:
        lines += _case_markdown(c)
    return "\n".join(lines)


def report_json(
    comparisons: Sequence[Comparison], info: RunInfo, sweep: Sweep | None = None
) -> str:
    """codes.json (or <sweep>.json): the run, the outcomes' units, every comparison."""
    data: dict[str, Any] = {
        **info.record(),
        "outcomes": {q: {"label": o.label, "unit": o.unit} for q, o in OUTCOMES.items()},
        "switches": dict(one_switch(s) for s in SWITCHES),
        "dialect_tolerance": DIALECT_TOLERANCE,
    }
    if sweep is not None:
        data["sweep"] = {**sweep.spec(), "name": sweep.name}
        data["members"] = [as_record(c) for c in comparisons]
    else:
        data["cases"] = [as_record(c) for c in comparisons]
    return json.dumps(data, indent=1, allow_nan=False) + "\n"


# -- a sweep ---------------------------------------------------------------------------


def sweep_summary_rows(comparisons: Sequence[Comparison]) -> list[list[str]]:
    """Per outcome over the members: LIGGGHTS' and LAMMPS' range, the largest relative
    difference and the member where it is, the switch with the largest difference
    summed over the members, and the largest remainder relative to LIGGGHTS."""
    done = [c for c in comparisons if c.complete]
    rows = []
    for q, o in OUTCOMES.items():

        def span(code: str, q: str = q) -> str:
            vals = [c.values[code][q] for c in done if math.isfinite(c.values[code][q])]
            return f"{min(vals):.4g} … {max(vals):.4g}" if vals else "–"

        rel = [c.significant(c.difference())[q] for c in done]
        finite = [(abs(r), r, c) for r, c in zip(rel, done, strict=True) if math.isfinite(r)]
        worst = max(finite, key=lambda t: t[0], default=None)
        weight = {s: math.fsum(abs(c.switch_differences()[s][q]) for c in done) for s in SWITCHES}
        top = max(SWITCHES, key=lambda s: weight[s])
        if max((c.largest_difference(q) for c in done), default=0.0) <= ROUND_OFF:
            top = "none (round-off)"
        rest = [abs(c.significant(c.remainder())[q]) for c in done]
        rest = [r for r in rest if math.isfinite(r)]
        rows.append(
            [
                o.label,
                o.unit,
                span(LIGGGHTS_ATTRITION),
                span(LAMMPS_ENGINE),
                "–" if worst is None else percent_text(worst[1]),
                "" if worst is None or worst[1] == 0.0 else worst[2].name,
                top if weight.get(top, 1.0) > 0.0 else "none",
                percent_text(max(rest, default=math.nan)),
            ]
        )
    return rows


SWEEP_SUMMARY_HEADER = [
    "outcome",
    "unit",
    "LIGGGHTS",
    "LAMMPS",
    "largest relative difference",
    "where",
    "main switch",
    "largest remainder",
]


def member_rows(comparisons: Sequence[Comparison]) -> list[list[str]]:
    """member, then each outcome's relative difference."""
    rows = []
    for c in comparisons:
        if not c.complete:
            rows.append([c.name, c.not_runnable or c.error or "incomplete"])
            continue
        rel = relative_cells(c, c.difference())
        rows.append([c.name, *(rel[q] for q in OUTCOMES)])
    return rows


def sweep_tables(comparisons: Sequence[Comparison], sweep: Sweep) -> list[TableData]:
    """The terminal table of a sweep: its summary by outcome."""
    return [
        TableData(
            f"{sweep.name}: LAMMPS − LIGGGHTS over {len(comparisons)} members",
            SWEEP_SUMMARY_HEADER,
            sweep_summary_rows(comparisons),
            left=2,
        )
    ]


def sweep_markdown(comparisons: Sequence[Comparison], sweep: Sweep, info: RunInfo) -> str:
    """<sweep>.md: the summary by outcome, the plots and the table of every member."""
    done = [c for c in comparisons if c.complete]
    worst = max((c.worst_dialect_error() for c in done), default=0.0)
    notes = sorted({n for c in done if (n := _attrition_note(c))})
    lines = [f"# LAMMPS against LIGGGHTS over the sweep {sweep.name}", "", *_info_lines(info)]
    lines += [
        "",
        *_md_table(SWEEP_SUMMARY_HEADER, sweep_summary_rows(comparisons)),
        "",
        *notes,
        "",
        f"The reference's dialects against the codes: largest difference {worst:.2g} of an "
        f"outcome's scale over {len(done)} members (tolerance {DIALECT_TOLERANCE:g}).",
        "",
        f"![values]({sweep.name}_values.png)",
        "",
        f"![attribution]({sweep.name}_attribution.png)",
        "",
        "Relative differences (LAMMPS − LIGGGHTS) / |LIGGGHTS|, member by member:",
        "",
        *_md_table(["member", *(o.label for o in OUTCOMES.values())], member_rows(comparisons)),
        "",
    ]
    return "\n".join(lines)


def write_cases(comparisons: Sequence[Comparison], out: Path, info: RunInfo) -> list[Path]:
    """codes.md, codes.json and a PNG a compared case in ``out`` (created)."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "codes.md", out / "codes.json"]
    atomic_write(written[0], cases_markdown(comparisons, info).encode())
    atomic_write(written[1], report_json(comparisons, info).encode())
    for c in comparisons:
        if c.complete and not c.round_off_only:
            written.append(out / f"{c.name}.png")
            atomic_write(written[-1], case_plot(c))
    return written


def write_sweep(
    comparisons: Sequence[Comparison], sweep: Sweep, out: Path, info: RunInfo
) -> list[Path]:
    """<sweep>.md, <sweep>.json and its two PNGs in ``out`` (created)."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / f"{sweep.name}.md", out / f"{sweep.name}.json"]
    atomic_write(written[0], sweep_markdown(comparisons, sweep, info).encode())
    atomic_write(written[1], report_json(comparisons, info, sweep).encode())
    if any(c.complete for c in comparisons):
        values_png, attribution_png = sweep_plots(sweep, comparisons)
        written += [out / f"{sweep.name}_values.png", out / f"{sweep.name}_attribution.png"]
        atomic_write(written[-2], values_png)
        atomic_write(written[-1], attribution_png)
    return written
