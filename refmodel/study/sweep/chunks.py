"""Which members run, and how: the block of members of a shard (``--shard K/N``), and
members run in chunks of :data:`CHUNK_MEMBERS` through
refmodel.integrate.ensemble.run_members, in member order."""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator

from refmodel.case.model import Case
from refmodel.integrate.contract import FixedStepMode
from refmodel.integrate.ensemble import MemberResult, run_members
from refmodel.integrate.modes import STANDARD
from refmodel.study.runs import advised_members
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.spec import Member, Sweep

#: members built and run together: one call of run_members, one block of sweep.csv
CHUNK_MEMBERS = 256


def parse_shard(text: str) -> tuple[int, int]:
    """``K/N`` (1 <= K <= N) as (K, N)."""
    try:
        k, n = (int(p) for p in text.split("/"))
    except ValueError:
        raise SweepError(f"--shard {text!r}: expected K/N, e.g. 2/3") from None
    if not 1 <= k <= n:
        raise SweepError(f"--shard {text!r}: need 1 <= K <= N")
    return k, n


def shard_range(total: int, k: int, n: int) -> tuple[int, int]:
    """The contiguous block of member indices [start, stop) of shard K of N: the
    blocks of K = 1..N cover 0..total once, their sizes differing by at most one."""
    return (k - 1) * total // n, k * total // n


def run_chunks(
    sweep: Sweep,
    start: int = 0,
    stop: int | None = None,
    mode: FixedStepMode = STANDARD,
    progress: Callable[[int], None] | None = None,
    chunk: int = CHUNK_MEMBERS,
) -> Iterator[tuple[list[Member], list[MemberResult]]]:
    """Members ``start`` to ``stop`` run in chunks of ``chunk`` through
    refmodel.integrate.ensemble.run_members, in member order: each chunk's members and results.
    ``progress(done)`` counts the members done."""
    for block, _cases, results in run_built_chunks(sweep, start, stop, mode, progress, chunk):
        yield block, results


def run_built_chunks(
    sweep: Sweep,
    start: int = 0,
    stop: int | None = None,
    mode: FixedStepMode = STANDARD,
    progress: Callable[[int], None] | None = None,
    chunk: int = CHUNK_MEMBERS,
) -> Iterator[tuple[list[Member], list[Case], list[MemberResult]]]:
    """:func:`run_chunks` with each chunk's cases as well (as built to run them). Each
    member's result carries its advisor's warnings and its run's
    (refmodel.study.runs.advised_members); a member that cannot be physics refuses
    the sweep (refmodel.integrate.run_warnings.UnresolvedRun, naming the member by its
    index in the sweep)."""
    stop = sweep.total if stop is None else stop
    done = 0
    members = sweep.members(start, stop)
    while True:
        block = list(itertools.islice(members, chunk))
        if not block:
            return
        cases = [sweep.build(m) for m in block]
        offset = done

        def tick(k: int, _total: int, offset: int = offset) -> None:
            if progress is not None:
                progress(offset + k)

        results = advised_members(cases, run_members(cases, mode, tick, [m.index for m in block]))
        done += len(block)
        yield block, cases, results
