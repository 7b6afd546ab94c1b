"""The error of a sweep that cannot be made or run."""

from __future__ import annotations


class SweepError(ValueError):
    """A sweep that cannot be run; the message names the axis (or member), the path or
    field, and the reason."""
