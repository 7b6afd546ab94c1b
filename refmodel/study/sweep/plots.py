"""The plots of a sweep (PNG), drawn from its folder's sweep.csv and sweep.json:
outcomes against one axis, heat maps over two, small multiples over more, scatter
plots for random or zipped axes.

Units: SI (m/s, rad/s), attrition as a volume fraction, angles in degrees.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.study.sweep.folder import CSV_NAME, read_columns
from refmodel.study.sweep.values import Values
from refmodel.write import atomic_write

Array = NDArray[np.float64]

#: every plot a sweep may write; those a sweep does not write are removed from its folder
PLOT_NAMES = ("outcomes.png", "wear_map.png", "restitution_map.png")
#: small multiples: at most this many panels (values of the axes after the first two)
MAX_PANELS = 12


def _axis_values(entry: dict[str, Any]) -> tuple[str, Values]:
    kind = next(k for k in entry if k != "path")
    return kind, Values(kind, tuple(float(x) for x in entry[kind]))


def write_plots(out: Path, meta: dict[str, Any]) -> list[Path]:
    """The plots of the sweep in ``out`` (from its sweep.csv), written as PNG; plots of
    an earlier sweep that this one does not make are removed."""
    images = plot_images(out / CSV_NAME, meta)
    written = []
    for name in PLOT_NAMES:
        path = out / name
        if name in images:
            atomic_write(path, images[name])
            written.append(path)
        else:
            path.unlink(missing_ok=True)
    return written


def plot_images(csv_path: Path, meta: dict[str, Any]) -> dict[str, bytes]:
    """PNG bytes by file name, over the axes of more than one value. One axis:
    outcomes.png, the main outcomes against it
    (lines for a grid, points for random values). Two axes or more: wear_map.png
    (particle 1's attrition) and restitution_map.png: heat maps over the first two
    axes of a product of grid axes (small multiples, at most MAX_PANELS, for the values
    of the others), else scatter plots of the first two axes coloured by the outcome."""
    # matplotlib on first use: refmodel's model modules load no plotting library
    import matplotlib

    matplotlib.use("Agg")

    vary = meta["spec"]["vary"]
    # an axis of one value sets a field for every member: nothing to plot against
    varied = [v for v in vary if _axis_values(v)[1].count > 1] or vary[:1]
    if meta["spec"]["combine"] == "product":
        vary = varied
    paths = [v["path"] for v in vary]
    wanted = [
        *paths,
        "restitution",
        "tangential_restitution",
        "attrition_1",
        "attrition_erosive_1",
        "attrition_abrasive_1",
        "omegax_1",
        "omegay_1",
        "omegaz_1",
    ]
    data = read_columns(csv_path, wanted)
    if len(data["member"]) == 0:
        return {}
    kinds = [_axis_values(v) for v in vary]
    units = {c["name"]: c["unit"] for c in meta["columns"]}
    labels = [f"{p} ({units[p]})" if units.get(p) else p for p in paths]
    title = f"{meta['name']} ({meta['engine']}, {meta['mode']})"
    if len(vary) == 1:
        return {"outcomes.png": _outcomes(data, paths[0], labels[0], kinds[0][1], meta, title)}
    grid = meta["spec"]["combine"] == "product" and not any(v.random for _, v in kinds[:2])
    images = {}
    for name, column, label in (
        ("wear_map.png", "attrition_1", "attrition of particle 1 (volume fraction)"),
        ("restitution_map.png", "restitution", "restitution (1)"),
    ):
        if grid:
            images[name] = _heat_maps(
                data, column, label, paths, labels, [v for _, v in kinds], title
            )
        else:
            images[name] = _scatter(
                data, column, label, paths, labels, [v for _, v in kinds], title
            )
    return images


def _png(fig: Any) -> bytes:
    # lazily, for start-up time: no plotting library at import
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def _spin(data: dict[str, Array], meta: dict[str, Any]) -> tuple[Array, str]:
    """Particle 1's rebound spin: along the impact frame's n x t (rad/s) if the sweep
    has one, else its magnitude."""
    omega = np.stack([data["omegax_1"], data["omegay_1"], data["omegaz_1"]], axis=1)
    frame = meta.get("impact_frame")
    if frame is not None:
        return omega @ np.array(frame["spin_axis"]), "spin of particle 1 along n × t (rad/s)"
    return np.linalg.norm(omega, axis=1), "|omega| of particle 1 (rad/s)"


def _outcomes(
    data: dict[str, Array],
    path: str,
    axis_label: str,
    values: Values,
    meta: dict[str, Any],
    title: str,
) -> bytes:
    # lazily, for start-up time: no plotting library at import
    import matplotlib.pyplot as plt

    x = data[path]
    order = np.argsort(x, kind="stable")
    style = {"marker": ".", "linestyle": "none"} if values.random else {"marker": "o"}
    spin, spin_label = _spin(data, meta)
    fig, axes = plt.subplots(3, 1, figsize=(7, 9), dpi=110, sharex=True, layout="constrained")
    panels: list[tuple[str, list[tuple[str, str]]]] = [
        ("restitution (1)", [("restitution", "normal"), ("tangential_restitution", "tangential")]),
        (
            "attrition of particle 1 (volume fraction)",
            [
                ("attrition_1", "attrition"),
                ("attrition_erosive_1", "erosive"),
                ("attrition_abrasive_1", "abrasive"),
            ],
        ),
    ]
    for ax, (ylabel, lines) in zip(axes[:2], panels, strict=True):
        for column, label in lines:
            ax.plot(x[order], data[column][order], label=label, **style)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize="small")
    axes[2].plot(x[order], spin[order], **style)
    axes[2].set_ylabel(spin_label)
    axes[2].set_xlabel(axis_label)
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if values.log:
            ax.set_xscale("log")
    axes[0].set_title(title)
    return _png(fig)


def _ticks(ax: Any, which: str, values: Array) -> None:
    """At most 8 ticks on a heat map's index axis, labelled by the values."""
    picks = np.unique(np.linspace(0, len(values) - 1, min(len(values), 8)).round().astype(int))
    labels = [f"{values[k]:.3g}" for k in picks]
    if which == "x":
        ax.set_xticks(picks, labels, rotation=45, fontsize="small")
    else:
        ax.set_yticks(picks, labels, fontsize="small")


def _heat_maps(
    data: dict[str, Array],
    column: str,
    label: str,
    paths: Sequence[str],
    labels: Sequence[str],
    values: Sequence[Values],
    title: str,
) -> bytes:
    """Heat maps of ``column`` over the first two axes, one panel a combination of the
    others' values (at most MAX_PANELS, spread evenly): member index
    m = (i0 L1 + i1) R + r for values i0, i1 of the first two axes and panel r."""
    # lazily, for start-up time: no plotting library at import
    import matplotlib.pyplot as plt

    lengths = [v.count for v in values]
    l0, l1 = lengths[0], lengths[1]
    rest = math.prod(lengths[2:])
    v0, v1 = values[0].generate(None), values[1].generate(None)
    o0, o1 = np.argsort(v0, kind="stable"), np.argsort(v1, kind="stable")
    member = data["member"].astype(np.int64)
    z = np.full((rest, l0, l1), np.nan)
    z[member % rest, member // (l1 * rest), (member // rest) % l1] = data[column]
    z = z[:, o0][:, :, o1]
    panels = np.unique(np.linspace(0, rest - 1, min(rest, MAX_PANELS)).round().astype(int))
    cols = min(len(panels), 4)
    nrows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(
        nrows,
        cols,
        figsize=(4.2 * cols + 1.2, 3.6 * nrows + 0.6),
        dpi=100,
        squeeze=False,
        layout="constrained",
    )
    finite = z[np.isfinite(z)]
    lo, hi = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 1.0)
    image = None
    for ax, r in zip(axes.flat, panels, strict=False):
        image = ax.imshow(
            np.ma.masked_invalid(z[r].T),
            origin="lower",
            aspect="auto",
            interpolation="nearest",
            vmin=lo,
            vmax=hi,
            cmap="viridis",
        )
        _ticks(ax, "x", v0[o0])
        _ticks(ax, "y", v1[o1])
        ax.set_xlabel(labels[0], fontsize="small")
        ax.set_ylabel(labels[1], fontsize="small")
        if rest > 1:
            ax.set_title(_panel_title(data, paths, member, rest, int(r)), fontsize="small")
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    if image is not None:
        fig.colorbar(image, ax=axes.ravel().tolist(), label=label, shrink=0.9)
    fig.suptitle(title + (f": {len(panels)} of {rest} panels" if len(panels) < rest else ""))
    return _png(fig)


def _panel_title(
    data: dict[str, Array], paths: Sequence[str], member: NDArray[np.int64], rest: int, r: int
) -> str:
    """The values of the axes after the first two in panel r (from any member in it)."""
    found = np.flatnonzero(member % rest == r)
    if not len(found):
        return "(no member here)"
    k = int(found[0])
    return ", ".join(f"{p}={data[p][k]:.4g}" for p in paths[2:])


def _scatter(
    data: dict[str, Array],
    column: str,
    label: str,
    paths: Sequence[str],
    labels: Sequence[str],
    values: Sequence[Values],
    title: str,
) -> bytes:
    """Every member a point at its values of the first two axes, coloured by ``column``."""
    # lazily, for start-up time: no plotting library at import
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5.5), dpi=110, layout="constrained")
    c = data[column]
    ok = np.isfinite(c)
    ax.scatter(data[paths[0]][~ok], data[paths[1]][~ok], c="lightgrey", s=10, label="no value")
    points = ax.scatter(data[paths[0]][ok], data[paths[1]][ok], c=c[ok], s=14, cmap="viridis")
    fig.colorbar(points, ax=ax, label=label)
    ax.set_xlabel(labels[0])
    ax.set_ylabel(labels[1])
    if values[0].log:
        ax.set_xscale("log")
    if values[1].log:
        ax.set_yscale("log")
    if (~ok).any():
        ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    more = f" (axes after the first two: {', '.join(paths[2:])})" if len(paths) > 2 else ""
    ax.set_title(title + more, fontsize="small")
    return _png(fig)
