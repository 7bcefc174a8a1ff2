"""Errors a user sees. Every message is one line: what is wrong and what to do."""


class FtgcError(Exception):
    """A user-facing error; the CLI prints it as one line and exits non-zero."""

    exit_code = 2


class ModelDefinitionError(FtgcError):
    """A loop or model definition is malformed (shapes, symbols, weights)."""


class DataFileError(FtgcError):
    """A data file is missing, truncated or does not match its recorded hash."""


class CheckFailed(FtgcError):
    """An SDC validity check failed at some point of the envelope."""

    exit_code = 1


class StaleGenerated(FtgcError):
    """generated/ differs from what models/ and templates/ produce."""

    exit_code = 1


class ManifestMismatch(FtgcError):
    """A compiled library or generated folder does not match its manifest."""
