"""The project's one exception family.

Every error a user can cause derives from :class:`BayesJumpError`; the CLI turns it
into one line on stderr and exit code 2. Messages say what is wrong *and* what to do.
"""

from __future__ import annotations

from pathlib import Path

__all__ = [
    "BayesJumpError",
    "ConfigError",
    "FitError",
    "InputError",
    "ModelSpecError",
    "SegmentationError",
    "TrackingError",
]


def _one_line(text: str) -> str:
    return text.replace("\r", "\\r").replace("\n", "\\n")


class BayesJumpError(Exception):
    """Base class of all errors bayesjump raises on purpose."""


class InputError(BayesJumpError):
    """A file or argument the user gave cannot be used.

    Parameters
    ----------
    message
        What is wrong and what to do about it.
    path
        The file concerned, if any; it is prefixed to the message.
    row
        1-based line number in that file, if the problem is on one line.
    """

    def __init__(self, message: str, *, path: str | Path | None = None, row: int | None = None):
        # One line whatever the file held: a quoted cell or a file name may carry line
        # breaks, which would split the CLI's one-line message.
        message = _one_line(str(message))
        self.path = None if path is None else _one_line(str(path))
        self.row = row
        self.reason = message
        where = ""
        if self.path is not None:
            where = self.path if row is None else f"{self.path}, line {row}"
            where += ": "
        super().__init__(where + message)


class ConfigError(BayesJumpError, ValueError):
    """A setting or argument out of its range (a negative SD, an unknown kind).

    Also a ``ValueError``, so code that catches ``ValueError`` keeps working.
    """


class SegmentationError(BayesJumpError):
    """A trajectory holds no usable jump (or one step of the classic algorithm failed)."""


class TrackingError(BayesJumpError):
    """Video tracking failed (marker never seen, unreadable video, ...)."""


class ModelSpecError(BayesJumpError):
    """A model specification (models/*.toml) is invalid."""


class FitError(BayesJumpError):
    """Inference could not produce a result."""
