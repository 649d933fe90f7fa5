"""Conversion of result dictionaries (numpy scalars and arrays, tuples) to plain JSON values.

Used by every layer that writes ``*.json`` results (``fits`` diagnoses, ``impact`` summaries,
sweeps): non-finite floats become ``null`` (JSON has no NaN), numpy integers/booleans/arrays become
Python ints/bools/lists, dictionary keys become strings.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["to_jsonable"]


def to_jsonable(obj):
    """A copy of ``obj`` made of dict/list/str/int/float/bool/None only (NaN/inf -> None)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj
