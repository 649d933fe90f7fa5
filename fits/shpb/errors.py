"""The error class of the Hopkinson-bar reduction, :class:`ShpbError`.

Raised by every module of :mod:`fits.shpb` for a record that cannot be read or reduced (the
message names the file, field, row or time concerned).  It derives from
:class:`bcpmat.errors.BcpError` (the toolkit's base error) and from ``ValueError``.
"""
from __future__ import annotations

from bcpmat.errors import BcpError

__all__ = ["ShpbError"]


class ShpbError(BcpError, ValueError):
    """A Hopkinson-bar record that cannot be reduced (the message says why and where)."""
