"""Unit statuses: ok, rejected (an expected outcome with a reason), failed (retryable)."""

from __future__ import annotations

import enum


class Status(str, enum.Enum):
    OK = "ok"  # done, outputs usable downstream
    REJECTED = "rejected"  # an expected outcome with a reason (dark probe, no valid view)
    FAILED = "failed"  # an error: class, message, traceback digest; retryable
    PENDING = "pending"  # planned, no manifest row yet (never written to a manifest)


class Rejected(Exception):
    """Raised by a stage to reject its whole unit with a reason."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason
