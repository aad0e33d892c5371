"""The one error form of the project's checks: ``name = value is invalid: allowed ...``.

    fail("revolutions", 0, "an integer in [1, 1000]")          # raises ValueError
    fail("delimiter", ";;", "one character", ImportError_)     # or a ValueError subclass of the caller

Every check of a bad argument, configuration value or parameter raises it, so a message names
the field, the value given and what is allowed, the same way everywhere.
"""
from __future__ import annotations

from typing import Mapping, NoReturn

__all__ = ["fail", "invalid", "allowed_text"]


def invalid(name: str, value, allowed: str) -> str:
    """The message: ``name = value!r is invalid: allowed allowed``."""
    return f"{name} = {value!r} is invalid: allowed {allowed}"


def fail(name: str, value, allowed: str, error: type[Exception] = ValueError) -> NoReturn:
    """Raise ``error`` (a ``ValueError`` by default) with the message of :func:`invalid`."""
    raise error(invalid(name, value, allowed))


def allowed_text(meta: Mapping, kind: type) -> str:
    """What a declared field accepts, in words (the text of its errors, descriptors and documentation),
    from its metadata: ``choices``, or ``lo`` / ``hi`` with ``lo_open`` / ``hi_open``, and its type."""
    if meta.get("choices"):
        return "one of " + ", ".join(repr(c) for c in meta["choices"])
    if kind is bool:
        return "true or false"
    lo, hi = meta.get("lo"), meta.get("hi")
    what = "an integer" if kind is int else "a finite number"
    if lo is None and hi is None:
        return what
    if hi is None:
        return f"{what} {'>' if meta['lo_open'] else '>='} {lo:g}"
    if lo is None:
        return f"{what} {'<' if meta['hi_open'] else '<='} {hi:g}"
    return f"{what} in {'(' if meta['lo_open'] else '['}{lo:g}, {hi:g}{')' if meta['hi_open'] else ']'}"
