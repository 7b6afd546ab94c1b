"""The report of ``attrition codes`` (harness.codes): tables for the terminal and in
markdown, JSON, and PNGs: a case's differences and their attribution by switch, a
sweep's outcomes and differences against its axis.

Files in the output folder: ``codes.md``, ``codes.json`` and ``<case>.png`` for cases;
``<sweep>.md``, ``<sweep>.json``, ``<sweep>_values.png`` and ``<sweep>_attribution.png``
for a sweep. Relative differences are of LIGGGHTS' value, in per cent.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import math
import os
import platform
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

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
from refmodel.study.sweep.spec import Sweep
from refmodel.write import atomic_write

#: the codes' names in tables
CODE_LABELS = {LIGGGHTS_ATTRITION: "LIGGGHTS", LAMMPS_ENGINE: "LAMMPS"}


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


# -- numbers as text ---------------------------------------------------------------------


def value_text(v: float) -> str:
    """A measured value: 6 significant digits; "–" where there is none."""
    return "–" if not math.isfinite(v) else f"{v:.6g}"


def diff_text(v: float) -> str:
    """An absolute difference: 3 significant digits, signed; 0 as "0"."""
    if not math.isfinite(v):
        return "–"
    return "0" if v == 0.0 else f"{v:+.3g}"


def percent_text(v: float) -> str:
    """A relative difference in per cent, signed; "–" where it has no meaning (the
    LIGGGHTS value is 0 and the difference is not, or neither run has the outcome)."""
    if not math.isfinite(v):
        return "–"
    return "0" if v == 0.0 else f"{100.0 * v:+.3g} %"


#: a difference at round-off level (Comparison.negligible), in tables
ROUND_OFF_TEXT = "≈0"


def _relative_cells(c: Comparison, differences: dict[str, float]) -> dict[str, str]:
    """Each outcome's difference relative to LIGGGHTS as text; round-off as ≈0."""
    rel = c.relative(differences)
    return {
        q: ROUND_OFF_TEXT if c.negligible(q, d) else percent_text(rel[q])
        for q, d in differences.items()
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
    rel = _relative_cells(c, diff)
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
    singles = {s: _relative_cells(c, d) for s, d in c.switch_differences().items()}
    total, rest = _relative_cells(c, c.switch_sum()), _relative_cells(c, c.remainder())
    whole = _relative_cells(c, c.reference_difference())
    codes = _relative_cells(c, c.difference())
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
        rel = _relative_cells(c, c.difference())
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


# -- plots -----------------------------------------------------------------------------

SWITCH_COLOURS = dict(zip(SWITCHES, ("C0", "C1", "C2", "C3", "C4", "C5"), strict=True))
#: line styles that tell apart switches whose curves lie on one another
SWITCH_STYLES = dict(zip(SWITCHES, ("-o", "--s", "-.^", "-v", ":x", "--+"), strict=True))


def _png(fig: Any) -> bytes:
    """The figure as a PNG of at most 128 colours: a third of the size of matplotlib's
    own for line and bar plots, so that docs/codes/ stays small in the repository."""
    import matplotlib.pyplot as plt
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    buf.seek(0)
    image = Image.open(buf).convert("RGB").quantize(colors=128, method=Image.Quantize.MEDIANCUT)
    out = io.BytesIO()
    image.save(out, format="PNG", optimize=True)
    return out.getvalue()


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _short(q: str) -> str:
    """An outcome's label over two lines, for an axis."""
    return OUTCOMES[q].label.replace(", ", ",\n")


def case_plot(c: Comparison) -> bytes:
    """PNG: above, the relative difference LAMMPS - LIGGGHTS of each outcome (symmetric
    log scale, per cent of LIGGGHTS' value); below, the share of that difference (in the
    reference) each switch makes alone, stacked, and the remainder: the parts add up to
    100 %."""
    plt = _pyplot()
    names = list(OUTCOMES)
    x = np.arange(len(names))
    fig, (top, bottom) = plt.subplots(
        2, 1, figsize=(9, 6.4), dpi=80, sharex=True, layout="constrained"
    )
    codes = c.significant(c.difference())
    text = _relative_cells(c, c.difference())
    heights = np.array([100.0 * codes[q] if math.isfinite(codes[q]) else 0.0 for q in names])
    top.bar(x, heights, color="0.35")
    for k, q in enumerate(names):
        top.annotate(
            text[q],
            (k, heights[k]),
            xytext=(0, 3 if heights[k] >= 0 else -10),
            textcoords="offset points",
            ha="center",
            fontsize="x-small",
        )
    small = np.abs(heights[heights != 0.0])
    top.set_yscale("symlog", linthresh=max(float(small.min()) if len(small) else 1e-3, 1e-6))
    top.margins(y=0.2)
    top.axhline(0.0, color="k", lw=0.6)
    top.set_ylabel("LAMMPS − LIGGGHTS (%)")
    top.set_title(f"{c.name}: LAMMPS against LIGGGHTS, and each switch's share")
    top.grid(True, axis="y", alpha=0.3)
    whole = c.reference_difference()
    parts = {**c.switch_differences(), "remainder": c.remainder()}
    up, down = np.zeros(len(names)), np.zeros(len(names))
    for label, diff in parts.items():
        h = np.array(
            [
                100.0 * diff[q] / whole[q]
                if math.isfinite(whole[q]) and whole[q] != 0.0 and not c.negligible(q, whole[q])
                else 0.0
                for q in names
            ]
        )
        base = np.where(h >= 0.0, up, down)
        bottom.bar(
            x,
            h,
            bottom=base,
            color=SWITCH_COLOURS.get(label, "0.8"),
            label=label,
            hatch="//" if label == "remainder" else None,
        )
        up, down = up + np.maximum(h, 0.0), down + np.minimum(h, 0.0)
    if not up.any() and not down.any():
        bottom.text(0.5, 0.5, "no difference", ha="center", va="center", transform=bottom.transAxes)
    span = max(float(up.max()), 100.0) - min(float(down.min()), 0.0)
    bottom.set_ylim(
        min(float(down.min()), 0.0) - 0.05 * span, max(float(up.max()), 100.0) + 0.05 * span
    )
    bottom.axhline(0.0, color="k", lw=0.6)
    bottom.axhline(100.0, color="k", lw=0.6, ls="--")
    bottom.set_ylabel("share of the difference (%)")
    bottom.grid(True, axis="y", alpha=0.3)
    bottom.legend(fontsize="x-small", loc="center left", bbox_to_anchor=(1.0, 0.5))
    bottom.set_xticks(x, [_short(q) for q in names], fontsize="small", rotation=35, ha="right")
    return _png(fig)


def _axis(sweep: Sweep, comparisons: Sequence[Comparison]) -> tuple[np.ndarray, str]:
    """The x values of a sweep's plots: the one axis with more than one value, else
    the member's position."""
    varying = [k for k, a in enumerate(sweep.axes) if len(a) > 1]
    if len(varying) == 1:
        k = varying[0]
        a = sweep.axes[k]
        label = a.path + (f" ({a.unit})" if a.unit else "")
        return np.array([c.axis_values[k] for c in comparisons], dtype=float), label
    return np.arange(len(comparisons), dtype=float), "member"


def sweep_plots(sweep: Sweep, comparisons: Sequence[Comparison]) -> tuple[bytes, bytes]:
    """PNGs: each outcome against the sweep's axis for both codes; and its difference
    LAMMPS - LIGGGHTS with each switch's part alone and the remainder."""
    plt = _pyplot()
    done = [c for c in comparisons if c.complete]
    x, label = _axis(sweep, done)
    order = np.argsort(x, kind="stable")
    x = x[order]
    done = [done[k] for k in order]
    names = list(OUTCOMES)

    def grid(title: str) -> tuple[Any, Any]:
        fig, axes = plt.subplots(3, 3, figsize=(11, 8.5), dpi=72, sharex=True, layout="constrained")
        fig.suptitle(title)
        for ax in axes[-1]:
            ax.set_xlabel(label)
        return fig, axes.ravel()

    fig, axes = grid(f"{sweep.name}: LIGGGHTS and LAMMPS")
    for ax, q in zip(axes, names, strict=True):
        for code, style in ((LIGGGHTS_ATTRITION, "-o"), (LAMMPS_ENGINE, "--s")):
            ax.plot(x, [c.values[code][q] for c in done], style, ms=3, label=CODE_LABELS[code])
        ax.set_title(f"{OUTCOMES[q].label} ({OUTCOMES[q].unit})", fontsize="small")
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small")
    values_png = _png(fig)

    fig, axes = grid(f"{sweep.name}: LAMMPS − LIGGGHTS, and each switch alone")
    for ax, q in zip(axes, names, strict=True):
        ax.set_title(f"{OUTCOMES[q].label} ({OUTCOMES[q].unit})", fontsize="small")
        ax.grid(True, alpha=0.3)
        biggest = max((c.largest_difference(q) for c in done), default=0.0)
        if biggest <= ROUND_OFF:
            ax.text(
                0.5,
                0.5,
                f"no difference above round-off\n(at most {biggest:.1g} of its scale)",
                ha="center",
                va="center",
                fontsize="small",
                transform=ax.transAxes,
            )
            ax.set_yticks([])
            continue
        ax.plot(x, [c.difference()[q] for c in done], "k-", lw=2.5, label="LAMMPS − LIGGGHTS")
        for s in SWITCHES:
            ax.plot(
                x,
                [c.switch_differences()[s][q] for c in done],
                SWITCH_STYLES[s],
                color=SWITCH_COLOURS[s],
                lw=1.2,
                ms=3,
                label=s,
            )
        ax.plot(x, [c.remainder()[q] for c in done], ":", color="0.4", label="remainder")
        ax.axhline(0.0, color="k", lw=0.5)
    handles, labels = axes[2].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=8, fontsize="small")
    return values_png, _png(fig)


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
        rel = _relative_cells(c, c.difference())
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
