"""The service's settings: one frozen object, read from ``ATTRITION_*`` environment variables."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, fields

#: Most contacts one ``POST /v1/wear/batch`` may carry.
MAX_BATCH = 1_000_000


@dataclass(frozen=True)
class Settings:
    """Every field can be set by ``ATTRITION_<FIELD>`` (upper case).

    - ``max_body_bytes``: the largest request body accepted (413 above it); enough for
      MAX_BATCH contacts with every field a column.
    - ``workers``, ``queue``: threads that run simulations and batches, and how many
      more jobs may wait for one (503 with Retry-After beyond that).
    - ``sim_max_work``: most particles x steps one simulation may ask for (422 above).
    - ``sim_timeout_s``: wall-clock limit of one job, queueing included (504 after it).
    - ``sim_max_rows``: most time-series rows (samples x particles) one answer may carry.
    - ``sweep_max_members``: most members one ``POST /v1/sweep`` may have (422 above).
    - ``sweep_max_work``: most members x steps of one sweep (422 above).
    - ``sweep_max_steps``: most steps one member of a sweep may take (422 above): the
      run's cost is mostly per step, so few members of many steps would pass the
      members x steps limit and still run for minutes.

    The sweep defaults keep a sweep under some 3 s on 2 cores shared with other work
    (docs/service.md has the measurements): a step costs some 0.3 ms plus a few us a
    member (in chunks of 256), and a member some 0.8 ms besides (built twice, its row).
    """

    host: str = "127.0.0.1"
    port: int = 8000
    max_body_bytes: int = 256 * 1024 * 1024
    workers: int = 1
    queue: int = 4
    sim_max_work: int = 10_000_000
    sim_timeout_s: float = 60.0
    sim_max_rows: int = 200_000
    sweep_max_members: int = 1024
    sweep_max_work: int = 1_000_000
    sweep_max_steps: int = 6000

    def __post_init__(self) -> None:
        for name in (
            "port",
            "max_body_bytes",
            "workers",
            "sim_max_work",
            "sim_timeout_s",
            "sim_max_rows",
            "sweep_max_members",
            "sweep_max_work",
            "sweep_max_steps",
        ):
            if not getattr(self, name) > 0:
                raise ValueError(f"ATTRITION_{name.upper()} must be > 0")
        if self.queue < 0:
            raise ValueError("ATTRITION_QUEUE must be >= 0")

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> Settings:
        """Settings from ``env`` (default: the process environment); a malformed value
        raises ValueError naming the variable."""
        env = os.environ if env is None else env
        values: dict[str, object] = {}
        for f in fields(cls):
            name = f"ATTRITION_{f.name.upper()}"
            if name in env:
                kind = type(getattr(cls(), f.name))
                try:
                    values[f.name] = kind(env[name])
                except ValueError:
                    raise ValueError(
                        f"{name}={env[name]!r} is not a valid {kind.__name__}"
                    ) from None
        return cls(**values)  # type: ignore[arg-type]
