"""sweep.csv: its columns (with their units) and rows, one row a member in member
order, streamed chunk by chunk into a temporary file beside it and renamed when the
last row is written (a failed run leaves no partial file). Numbers are written with
``repr`` (they read back exactly).

Units: SI (m, s, m/s, rad/s, J, kg), attrition as a volume fraction.
"""

from __future__ import annotations

import csv
import math
import os
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

from refmodel.integrate.ensemble import MemberResult
from refmodel.integrate.run_warnings import codes
from refmodel.study.sweep.spec import Member, Sweep


@dataclass(frozen=True)
class Column:
    """A column of sweep.csv: its name and unit ("1" dimensionless, "" for labels)."""

    name: str
    unit: str


#: the first contact's outcome (refmodel.integrate.outcome.ContactOutcome), empty without contact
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
            # the codes of the member's warnings joined by ";" (docs/model.md, "Warnings")
            Column("warnings", ""),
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
            # an outcome that is undefined (nan: a contact that has not ended, a head-on
            # contact's tangential restitution) is an empty cell: no row holds a non-finite number
            out += [
                _num(x) if math.isfinite(x) else ""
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
        out.append(codes(result.warnings))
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
