"""Input errors that name the offending field and its allowed range.

Every definition object validates itself before any FE work starts; loaders prefix the field path
(e.g. ``bridge.spans[1]``) so that a user editing a TOML file knows exactly what to change.
"""
from __future__ import annotations


class DefinitionError(ValueError):
    """A definition or scenario field is missing, misspelled or out of its allowed range.

    ``field`` is the dotted path of the offending field, ``allowed`` a human-readable statement of
    what would be accepted.
    """

    def __init__(self, field: str, message: str, allowed: str = "") -> None:
        self.field = field
        self.detail = message
        self.allowed = allowed
        text = f"{field}: {message}"
        if allowed:
            text += f" (allowed: {allowed})"
        super().__init__(text)

    def with_prefix(self, prefix: str) -> "DefinitionError":
        """The same error with ``prefix`` put in front of the field path."""
        if not prefix:
            return self
        sep = "" if self.field.startswith("[") else "."
        return DefinitionError(f"{prefix}{sep}{self.field}", self.detail, self.allowed)


class SolverError(RuntimeError):
    """The time integration stopped; ``time`` is the simulated time reached [s]."""

    def __init__(self, time: float, cause: str) -> None:
        self.time = time
        self.cause = cause
        super().__init__(f"solver stopped at t = {time:.6g} s: {cause}")
