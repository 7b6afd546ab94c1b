"""Writing files: replaced at once, so that no reader sees one half-written
(:func:`atomic_write`); and markdown tables (:func:`md_table`)."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterable, Sequence
from pathlib import Path


def atomic_write(path: Path, data: bytes, in_place: bool = False) -> None:
    """Replace ``path`` by ``data`` at once (a temporary file beside it, renamed).
    ``in_place``: a file rewritten where it is (refmodel.study.expect.update_file) keeps its
    mode, and the data reach the disk before the rename."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            if in_place:
                fh.flush()
                os.fsync(fh.fileno())
        if in_place:
            os.chmod(tmp, path.stat().st_mode & 0o7777)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def md_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> list[str]:
    """The lines of a markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]
