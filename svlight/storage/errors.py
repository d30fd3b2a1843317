"""Errors of the storage layer (the engine's ``BuildError`` family includes them by subclassing)."""


class StorageError(RuntimeError):
    """The build root cannot be used as asked (the message names the root and what to do)."""


class LockError(StorageError):
    """Another live build (or gc, compact, repair) holds the root."""
