"""The service's settings: one frozen object, read from ``ATTRITION_*`` environment variables."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass

#: Most contacts one ``POST /v1/wear/batch`` may carry.
MAX_BATCH = 1_000_000


@dataclass(frozen=True)
class Settings:
    """``max_body_bytes``: the largest request body accepted (413 above it); enough for
    MAX_BATCH contacts with every field a column."""

    host: str = "127.0.0.1"
    port: int = 8000
    max_body_bytes: int = 256 * 1024 * 1024

    @classmethod
    def from_env(cls, env: Mapping[str, str] | None = None) -> Settings:
        env = os.environ if env is None else env
        base = cls()
        return cls(
            host=env.get("ATTRITION_HOST", base.host),
            port=int(env.get("ATTRITION_PORT", base.port)),
            max_body_bytes=int(env.get("ATTRITION_MAX_BODY_BYTES", base.max_body_bytes)),
        )
