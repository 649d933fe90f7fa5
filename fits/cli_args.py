"""Argument readers the ``fits`` commands share (``bcp fit``, ``bcp fit-impact``): one-line
errors naming the option and the value."""
from __future__ import annotations

from bcpmat.errors import InputError

__all__ = ["parse_pairs", "parse_bounds"]


def parse_pairs(items, what, conv) -> dict:
    """``["NAME=VALUE", ...]`` -> ``{NAME: conv(VALUE)}``; ``what`` names the option in errors."""
    out = {}
    for it in items or ():
        if "=" not in it:
            raise InputError(f"{what} must look like NAME=VALUE, got {it!r}")
        k, v = it.split("=", 1)
        try:
            out[k.strip()] = conv(v.strip())
        except ValueError:
            raise InputError(f"{what} {it!r}: cannot read the value {v!r}") from None
    return out


def parse_bounds(text) -> tuple[float, float]:
    """``"LO:HI"`` -> (LO, HI) (a ValueError for anything else, reported by :func:`parse_pairs`)."""
    lo, hi = text.split(":")
    return float(lo), float(hi)
