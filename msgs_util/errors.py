"""The one error form of the project's checks: ``name = value is invalid: allowed ...``.

    fail("revolutions", 0, "an integer in [1, 1000]")          # raises ValueError
    fail("delimiter", ";;", "one character", ImportError_)     # or a ValueError subclass of the caller

Every check of a bad argument, configuration value or parameter raises it, so a message names
the field, the value given and what is allowed, the same way everywhere.
"""
from __future__ import annotations

from typing import NoReturn

__all__ = ["fail", "invalid"]


def invalid(name: str, value, allowed: str) -> str:
    """The message: ``name = value!r is invalid: allowed allowed``."""
    return f"{name} = {value!r} is invalid: allowed {allowed}"


def fail(name: str, value, allowed: str, error: type[Exception] = ValueError) -> NoReturn:
    """Raise ``error`` (a ``ValueError`` by default) with the message of :func:`invalid`."""
    raise error(invalid(name, value, allowed))
