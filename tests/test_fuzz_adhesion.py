"""Property-based fuzzing of the adhesion readers (adhesion JSON files, impact test sets): every
outcome is a valid result or the library's own error (a BcpError) with a message."""
import json
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bcpmat.errors import BcpError
from fits.impact_testset import load_impact_testset
from impact.cohesive import AdhesionModel, table3

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow])
JUNK = st.recursive(st.none() | st.booleans() | st.integers(-10**6, 10**6) | st.floats(allow_nan=True)
                    | st.text(max_size=8), lambda c: st.lists(c, max_size=3) | st.dictionaries(st.text(max_size=6), c,
                                                                                           max_size=3), max_leaves=8)
VALID = table3().to_dict()


def _paths():
    return [p for p in _walk(VALID)]


def _walk(d, prefix=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield prefix + (k,)
            yield from _walk(v, prefix + (k,))


PATHS = list(_walk(VALID))


def _mutate(path, value):
    d = json.loads(json.dumps(VALID))
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return d


@SETTINGS
@given(st.binary(max_size=300))
def test_adhesion_file_random_bytes(raw):
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / "a.json"
        p.write_bytes(raw)
        try:
            AdhesionModel.from_json(p)
        except BcpError as exc:
            assert str(exc)


@SETTINGS
@given(st.sampled_from(PATHS), JUNK)
def test_adhesion_file_one_field_replaced(path, value):
    d = _mutate(path, value)
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / "a.json"
        p.write_text(json.dumps(d))
        try:
            m = AdhesionModel.from_json(p)
        except BcpError as exc:
            assert str(exc)
        else:
            assert m.kernel_params().size > 0


ROWS = st.lists(st.tuples(st.sampled_from(["100", "-5", "0", "abc", "", "1e400", "nan", "300"]),
                          st.sampled_from(["0.5", "", "1.2", "-0.1", "x", "0"]),
                          st.sampled_from(["true", "false", "1", "0", "maybe", ""]),
                          st.sampled_from(["", "I", "II", "III", "IV"])), max_size=6)


@SETTINGS
@given(ROWS, st.booleans())
def test_impact_testset_cells(rows, with_region):
    head = "velocity_m_per_s,e,bonded" + (",region" if with_region else "")
    lines = [head] + [",".join(r if with_region else r[:3]) for r in rows]
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / "i.csv"
        p.write_text("\n".join(lines) + "\n")
        try:
            ts = load_impact_testset(p)
        except BcpError as exc:
            assert str(exc)
        else:
            assert all(t.velocity > 0 and t.region in ("I", "II", "III") for t in ts)


@SETTINGS
@given(st.binary(max_size=200))
def test_impact_testset_random_bytes(raw):
    with tempfile.TemporaryDirectory() as td:
        p = Path(td) / "i.csv"
        p.write_bytes(raw)
        try:
            load_impact_testset(p)
        except BcpError as exc:
            assert str(exc)
