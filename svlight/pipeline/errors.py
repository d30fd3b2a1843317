"""Errors that stop a whole build (one-line messages for the CLI) and the build's exit codes."""

# The root lock belongs to the storage layer below the engine; the CLI reports it like a build error (exit 2).
from svlight.storage.errors import LockError

__all__ = ["BuildError", "EnvironmentFault", "LockError"]

EXIT_OK = 0
EXIT_UNITS_FAILED = 1  # some units recorded as failed (their input or numbers); verify: not clean
EXIT_USAGE = 2  # bad command line or config, or the root is locked by another build
EXIT_ENVIRONMENT = 3  # the machine, not a unit: disk full, permissions, I/O, lost cluster, interrupted


class BuildError(RuntimeError):
    pass


class EnvironmentFault(BuildError):
    """A fault of the machine or the cluster, not of any unit: nothing is recorded, re-run to resume.

    The message is one line naming the cause, where it happened and what to do.
    """

    def __init__(self, message: str):
        super().__init__(message)
