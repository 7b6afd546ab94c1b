"""What a sweep writes into its folder, and the joining of shards.

- ``sweep.csv``: one row a member, in member order, streamed chunk by chunk into a
  temporary file beside it and renamed when the last row is written (a failed run
  leaves no partial file). Numbers are written with ``repr`` (they read back exactly).
- ``sweep.json``: the spec, the mode, the members (total, this folder's range), the
  elapsed seconds, the engine ("reference") and the columns with their units.
- plots (PNG): outcomes against one axis, heat maps over two, small multiples over more,
  scatter plots for random or zipped axes.

Units: SI (m, s, m/s, rad/s, J, kg), attrition as a volume fraction, angles in degrees.
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from refmodel.identity import REFERENCE
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.ensemble import MemberResult
from refmodel.integrate.modes import STANDARD
from refmodel.study.sweep.chunks import run_built_chunks
from refmodel.study.sweep.expect import (
    ExpectCheck,
    check_expectations,
    merged_records,
    reference_values,
)
from refmodel.study.sweep.spec import Member, Sweep
from refmodel.study.sweep.values import Values
from refmodel.write import atomic_write

Array = NDArray[np.float64]

CSV_NAME = "sweep.csv"
JSON_NAME = "sweep.json"
#: every plot a sweep may write; those a sweep does not write are removed from its folder
PLOT_NAMES = ("outcomes.png", "wear_map.png", "restitution_map.png")
#: small multiples: at most this many panels (values of the axes after the first two)
MAX_PANELS = 12
ENGINE = REFERENCE


class SweepOutputError(ValueError):
    """A sweep folder that cannot be read or merged; the message names the folder."""


@dataclass(frozen=True)
class Column:
    """A column of sweep.csv: its name and unit ("1" dimensionless, "" for labels)."""

    name: str
    unit: str


#: the first contact's outcome (refmodel.outcome.ContactOutcome), empty without contact
CONTACT_COLUMNS = (
    Column("restitution", "1"),
    Column("tangential_restitution", "1"),
    Column("contact_duration", "s"),
    Column("max_overlap", "m"),
)


@dataclass(frozen=True)
class Layout:
    """Which columns the base case's settings call for; the settings are not numeric,
    so no axis changes them and every member has the same columns."""

    bodies: int
    coating: bool
    species: bool
    heat: bool

    @classmethod
    def of(cls, sweep: Sweep) -> Layout:
        s = sweep.case.contact.settings
        return cls(
            bodies=len(sweep.case.bodies),
            coating=s.on("coating_attrition"),
            species=s.coating_species_name is not None,
            heat=s.on("heating_tangential_history"),
        )

    def state_columns(self, k: int) -> list[Column]:
        """Particle k's (1-based) state at the end of the run."""
        return [Column(f"v{c}_{k}", "m/s") for c in "xyz"] + [
            Column(f"omega{c}_{k}", "rad/s") for c in "xyz"
        ]

    def wear_columns(self, k: int) -> list[Column]:
        cols = [
            Column(f"attrition_{k}", "1"),
            Column(f"attrition_erosive_{k}", "1"),
            Column(f"attrition_abrasive_{k}", "1"),
        ]
        if self.coating:
            cols.append(Column(f"coating_{k}", "1"))
        if self.species:
            cols.append(Column(f"species_mass_{k}", "kg"))
        if self.heat:
            cols.append(Column(f"frictionalHeat_{k}", "J"))
        return cols

    def outcome_columns(self) -> list[Column]:
        ks = range(1, self.bodies + 1)
        return [
            *(c for k in ks for c in self.state_columns(k)),
            *CONTACT_COLUMNS,
            *(c for k in ks for c in self.wear_columns(k)),
            Column("no_contact", ""),
        ]

    def cells(self, result: MemberResult) -> list[str]:
        """The outcome cells of one member, in :meth:`outcome_columns` order."""
        out: list[str] = []
        for i in range(self.bodies):
            out += [_num(x) for x in (*result.v[i], *result.omega[i])]
        o = result.outcome
        if o is None:
            out += [""] * len(CONTACT_COLUMNS)
        else:
            out += [
                _num(x)
                for x in (
                    o.restitution,
                    o.tangential_restitution,
                    o.contact_duration,
                    o.max_overlap,
                )
            ]
        for i in range(self.bodies):
            wear = [result.attrition[i], result.erosive[i], result.abrasive[i]]
            if self.coating:
                wear.append(result.coating[i])
            if self.species:
                wear.append(result.species_mass[i])
            if self.heat:
                wear.append(result.heat[i])
            out += [_num(x) for x in wear]
        out.append("" if o is not None else (result.no_contact or "no contact"))
        return out


def _num(x: Any) -> str:
    """A number as its shortest exact text (``repr`` of the float: reads back exactly)."""
    return repr(float(x))


def columns(sweep: Sweep) -> list[Column]:
    """Every column of sweep.csv: ``member``, one an axis (named by its path), then
    the outcomes (:class:`Layout`)."""
    axes = [Column(a.path, a.unit or "") for a in sweep.axes]
    return [Column("member", ""), *axes, *Layout.of(sweep).outcome_columns()]


def rows(
    sweep: Sweep, members: Sequence[Member], results: Sequence[MemberResult]
) -> Iterator[list[str]]:
    """The csv rows of a chunk of members and their results."""
    layout = Layout.of(sweep)
    for m, r in zip(members, results, strict=True):
        yield [str(m.index), *(_cell(v) for v in m.values), *layout.cells(r)]


def _cell(v: float | int) -> str:
    return str(v) if isinstance(v, int) else _num(v)


class StreamedCsv:
    """A csv file written row block by row block into a temporary file beside
    ``path``, renamed to ``path`` by :meth:`commit`; left without a commit (an error,
    an interrupt) the temporary file is removed and ``path`` is untouched."""

    def __init__(self, path: Path, header: Sequence[str]) -> None:
        self.path = path
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
        self._tmp = Path(tmp)
        self._fh = os.fdopen(fd, "w", newline="", encoding="utf-8")
        self._writer = csv.writer(self._fh, lineterminator="\n")
        self._writer.writerow(header)
        self.rows = 0

    def write(self, block: Iterable[Sequence[str]]) -> None:
        for row in block:
            self._writer.writerow(row)
            self.rows += 1
        self._fh.flush()

    def commit(self) -> None:
        self._fh.close()
        os.replace(self._tmp, self.path)

    def __enter__(self) -> StreamedCsv:
        return self

    def __exit__(
        self,
        kind: type[BaseException] | None,
        err: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if not self._fh.closed:
            self._fh.close()
        self._tmp.unlink(missing_ok=True)


def _write_json(path: Path, data: dict[str, Any]) -> None:
    atomic_write(path, (json.dumps(data, indent=2, allow_nan=False) + "\n").encode())


def run_sweep(
    sweep: Sweep,
    out: Path,
    mode: FixedStepMode = STANDARD,
    start: int = 0,
    stop: int | None = None,
    shard: str | None = None,
    progress: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Run members ``start`` to ``stop`` (``shard`` "K/N" names the block) and write
    sweep.csv, sweep.json and the plots into ``out`` (created). The members must have
    been validated (Sweep.validate): an error midway leaves no sweep.csv or sweep.json
    of this run. Returns what sweep.json holds."""
    stop = sweep.total if stop is None else stop
    out.mkdir(parents=True, exist_ok=True)
    cols = columns(sweep)
    began = time.perf_counter()
    checks = [ExpectCheck(e) for e in sweep.expect]
    with StreamedCsv(out / CSV_NAME, [c.name for c in cols]) as table:
        for members, cases, results in run_built_chunks(sweep, start, stop, mode, progress):
            table.write(rows(sweep, members, results))
            if checks:
                indexed = [(m.index, c) for m, c in zip(members, cases, strict=True)]
                check_expectations(checks, indexed, reference_values(results))
        elapsed = time.perf_counter() - began
        meta = {
            "name": sweep.name,
            "engine": ENGINE,
            "mode": mode.name,
            "sweep_hash": sweep.sweep_hash(mode.name),
            "spec": sweep.spec(),
            "members": {"total": sweep.total, "start": start, "stop": stop, "shard": shard},
            "elapsed_s": elapsed,
            "columns": [{"name": c.name, "unit": c.unit} for c in cols],
            "impact_frame": None if sweep.frame is None else sweep.frame.describe(),
            "expect": [c.record() for c in checks],
        }
        table.commit()
    return _finish(out, meta)


def _finish(out: Path, meta: dict[str, Any]) -> dict[str, Any]:
    """Plots from the folder's sweep.csv, then sweep.json (last: a folder with a
    sweep.json is complete)."""
    plots = write_plots(out, meta)
    meta = {**meta, "plots": [p.name for p in plots]}
    _write_json(out / JSON_NAME, meta)
    return meta


# -- reading a folder back -----------------------------------------------------------


def read_meta(folder: Path) -> dict[str, Any]:
    """The sweep.json of ``folder``; SweepOutputError naming the folder if it has none."""
    path = folder / JSON_NAME
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SweepOutputError(
            f"{folder}: no {JSON_NAME}: not a (finished) sweep's folder"
        ) from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SweepOutputError(f"{folder}: {JSON_NAME} cannot be read: {err}") from None
    for key in ("sweep_hash", "members", "columns", "spec", "name", "mode"):
        if key not in meta:
            raise SweepOutputError(f"{folder}: {JSON_NAME} has no '{key}': not a sweep's record")
    return dict(meta)


def read_columns(path: Path, names: Sequence[str]) -> dict[str, Array]:
    """The named columns of a sweep.csv as floats (an empty cell: nan); ``member`` too."""
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        where = {n: header.index(n) for n in (*names, "member") if n in header}
        data: dict[str, list[float]] = {n: [] for n in where}
        for row in reader:
            for n, k in where.items():
                data[n].append(float(row[k]) if row[k] != "" else math.nan)
    return {n: np.array(v, dtype=np.float64) for n, v in data.items()}


# -- plots ---------------------------------------------------------------------------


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


# -- merging shards ------------------------------------------------------------------


def merge(folders: Sequence[Path], out: Path | None = None) -> tuple[Path, dict[str, Any]]:
    """Join the shards in ``folders`` into ``out`` (default: out/sweeps/<name>): the
    same sweep (sweep hash), every member exactly once. Writes sweep.csv, sweep.json
    and the plots; SweepOutputError naming the folder and the reason, and nothing
    written, if they do not join."""
    if not folders:
        raise SweepOutputError("merge needs the folders of the shards")
    metas = [(f, read_meta(f)) for f in folders]
    first, meta0 = metas[0]
    for folder, meta in metas[1:]:
        if meta["sweep_hash"] != meta0["sweep_hash"]:
            raise SweepOutputError(
                f"{folder}: a different sweep from {first} (sweep hash {meta['sweep_hash'][:12]}, "
                f"not {meta0['sweep_hash'][:12]}: another case, axes, seed or mode)"
            )
    total = int(meta0["members"]["total"])
    ordered = sorted(metas, key=lambda fm: (fm[1]["members"]["start"], fm[1]["members"]["stop"]))
    reached, last = 0, None
    if len({f.resolve() for f in folders}) < len(folders):
        twice = next(
            f for k, f in enumerate(folders) if f.resolve() in {g.resolve() for g in folders[:k]}
        )
        raise SweepOutputError(f"{twice}: given twice")
    for folder, meta in ordered:
        start, stop = int(meta["members"]["start"]), int(meta["members"]["stop"])
        if start > reached:
            after = f"after {last}, " if last is not None else ""
            raise SweepOutputError(
                f"{folder}: members {reached}..{start - 1} are missing ({after}before this "
                "shard): a shard is not given"
            )
        if start < reached:
            raise SweepOutputError(
                f"{folder}: members {start}..{min(stop, reached) - 1} are also in {last}"
            )
        reached, last = stop, folder
    if reached < total:
        raise SweepOutputError(
            f"{last}: members {reached}..{total - 1} are missing (after this shard): a shard "
            "is not given"
        )
    out = out if out is not None else Path("out") / "sweeps" / str(meta0["name"])
    out.mkdir(parents=True, exist_ok=True)
    header = [c["name"] for c in meta0["columns"]]
    with StreamedCsv(out / CSV_NAME, header) as table:
        for folder, meta in ordered:
            table.write(_shard_rows(folder, meta, header))
        merged = {
            **{k: v for k, v in meta0.items() if k != "plots"},
            "members": {"total": total, "start": 0, "stop": total, "shard": None},
            "elapsed_s": math.fsum(float(m["elapsed_s"]) for _, m in metas),
            "expect": merged_records([m.get("expect", []) for _, m in ordered]),
            "merged_from": [
                {
                    "folder": str(f),
                    "shard": m["members"]["shard"],
                    "start": m["members"]["start"],
                    "stop": m["members"]["stop"],
                    "elapsed_s": m["elapsed_s"],
                }
                for f, m in ordered
            ],
        }
        table.commit()
    return out, _finish(out, merged)


def _shard_rows(folder: Path, meta: dict[str, Any], header: list[str]) -> Iterator[list[str]]:
    """The rows of a shard's sweep.csv, checked to be its members start..stop-1 in
    order, each once."""
    path = folder / CSV_NAME
    start, stop = int(meta["members"]["start"]), int(meta["members"]["stop"])
    try:
        fh = open(path, newline="", encoding="utf-8")
    except OSError as err:
        raise SweepOutputError(f"{folder}: {CSV_NAME} cannot be read: {err.strerror}") from None
    with fh:
        reader = csv.reader(fh)
        if next(reader, None) != header:
            raise SweepOutputError(f"{folder}: {CSV_NAME} has other columns than {JSON_NAME} says")
        expected = start
        for row in reader:
            got = int(row[0]) if row and row[0].isdigit() else None
            if got != expected:
                if got is None:
                    what = f"a row without a member index after member {expected - 1}"
                elif start <= got < expected:
                    what = f"member {got} is duplicated"
                elif expected < got < stop:
                    what = f"member {expected} is missing"
                else:
                    what = f"member {got} is outside the shard's members {start}..{stop - 1}"
                raise SweepOutputError(f"{folder}: {CSV_NAME}: {what}")
            expected += 1
            yield row
        if expected != stop:
            raise SweepOutputError(
                f"{folder}: {CSV_NAME}: members {expected}..{stop - 1} are missing"
            )
