"""Errors that stop a whole build before any unit runs (one-line messages for the CLI)."""


class BuildError(RuntimeError):
    pass


class LockError(BuildError):
    """Another live build holds the root."""
