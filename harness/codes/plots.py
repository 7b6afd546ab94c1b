"""The plots of ``attrition codes`` (PNG): a case's relative differences and each
switch's share of them; a sweep's outcomes in both codes and their differences, with
each switch's part, against its axis. Relative differences are of LIGGGHTS' value, in
per cent; outcomes in their units (harness.codes.runs.OUTCOMES)."""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from harness.codes.runs import (
    LAMMPS_ENGINE,
    LIGGGHTS_ATTRITION,
    OUTCOMES,
    ROUND_OFF,
    SWITCHES,
    Comparison,
)
from harness.codes.text import CODE_LABELS, relative_cells
from refmodel.study.sweep.spec import Sweep

SWITCH_COLOURS = dict(zip(SWITCHES, ("C0", "C1", "C2", "C3", "C4", "C5"), strict=True))
#: line styles that tell apart switches whose curves lie on one another
SWITCH_STYLES = dict(zip(SWITCHES, ("-o", "--s", "-.^", "-v", ":x", "--+"), strict=True))


def _png(fig: Any) -> bytes:
    """The figure as a PNG of at most 128 colours: a third of the size of matplotlib's
    own for line and bar plots, so that docs/codes/ stays small in the repository."""
    # lazily, for start-up time: no plotting library at import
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
    # matplotlib on first use: harness's modules but its commands load no plotting library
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
    text = relative_cells(c, c.difference())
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
