"""The one error type for bad user input (configs, URDFs, scenarios)."""

from __future__ import annotations


class ConfigError(ValueError):
    """Bad user input, reported on one line as ``FILE: KEY: reason``.

    Parameters
    ----------
    source : str
        The file (or topic / parameter namespace) the bad value came from.
    key : str
        Dotted path of the offending key, e.g. ``wheels[1].radius``.
    reason : str
        What is wrong and what was expected.
    """

    def __init__(self, source: str, key: str, reason: str) -> None:
        self.source = str(source)
        self.key = key
        self.reason = reason
        super().__init__(f"{self.source}: {key}: {reason}")
