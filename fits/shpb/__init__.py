"""Split-Hopkinson (Kolsky) pressure-bar reduction (package; see ``docs/shpb.md``)."""
from __future__ import annotations

from .reduction import *  # noqa: F401,F403
from .reduction import __all__  # noqa: F401
