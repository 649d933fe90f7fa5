"""The toolkit's error hierarchy.

Every error that ``bcpmat``, ``fits`` or ``impact`` raises for bad input or for a computation that
cannot go on derives from :class:`BcpError`.  Its message is meant for the user: it names the file,
row, column, parameter, element, step, time and value concerned.  The ``bcp`` command turns any
``BcpError`` into one line on stderr and a non-zero exit code (``--debug`` shows the traceback).

Each concrete error also derives from the built-in exception a Python user would expect
(``ValueError`` for bad input, ``RuntimeError`` for a failed computation), so
``except ValueError`` keeps working.
"""
from __future__ import annotations

__all__ = ["BcpError", "InputError", "UnknownNameError"]


class BcpError(Exception):
    """Base class of every error the toolkit raises (bad input or a failed computation)."""


class InputError(BcpError, ValueError):
    """Bad input that is not covered by a more specific error (an option, an array shape, a model
    setting); the message names it and its value."""


class UnknownNameError(BcpError, KeyError):
    """An unknown name (effect, catalogue entry, state variable, preset); the message lists the
    known ones."""

    def __str__(self) -> str:  # KeyError would show the repr of the message
        return str(self.args[0]) if self.args else ""
