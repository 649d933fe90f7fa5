"""Conversion of result dictionaries (numpy scalars and arrays, tuples) to plain JSON values.

Used by every layer that writes ``*.json`` results (``fits`` diagnoses, ``impact`` summaries,
sweeps): non-finite floats become ``null`` (JSON has no NaN), numpy integers/booleans/arrays become
Python ints/bools/lists, dictionary keys become strings.  :func:`write_json` writes such a file
atomically (checkpoints and per-run results that a resumed run reads back).
"""
from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

__all__ = ["to_jsonable", "write_json"]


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


def write_json(path, obj, indent: int = 1) -> Path:
    """Write ``to_jsonable(obj)`` to ``path`` atomically: into a temporary file of this process beside
    it, then renamed over it, so that a reader (a resumed run, a concurrent worker) never sees a half
    file and an interrupted write leaves the previous version.  Creates the parent folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f"{path.name}.tmp{os.getpid()}")
    tmp.write_text(json.dumps(to_jsonable(obj), indent=indent))
    os.replace(tmp, path)
    return path
