"""Property-based fuzzing (hypothesis) of the three input readers.

* the test-set loader ``fits.testset.load_testset`` (manifest ``tests.csv`` + curve CSVs,
  ``docs/data.md``);
* the parameter loader ``bcpmat.MaterialParameters.from_json`` (``bcpmat/params.py``);
* the SHPB readers ``fits.shpb.read_input_sheet``, ``read_scope_csv`` and ``load_record``
  (``docs/shpb.md``), on a small copy of the real PMMA record
  (``data/external/pmma_minikolsky_lanl_hoppybar``).

The property, for every input: the reader either returns a valid result (checked below: finite
SI values in range, as the docs promise) or raises the library's own error, an instance of
:class:`bcpmat.errors.BcpError` with a non-empty one-line message.  Any other exception
(``KeyError``, ``IndexError``, ``TypeError``, ``UnicodeDecodeError``, a pandas or numpy error,
...) fails the test.  ``FileNotFoundError`` is accepted only for a path that really does not
exist.  The inputs are both random bytes and structured mutations of valid files (one cell
replaced, a column renamed, dropped or duplicated, rows swapped, truncated files, BOMs, other
encodings and line endings, ...), which reach far deeper into the readers.

``derandomize=True`` makes every run test the same examples (reproducible CI); the whole file
runs in well under a minute.  Below the properties: plain regression tests of each reader bug the
fuzzing found.
"""
from __future__ import annotations

import json
import math
import os
import re
import tempfile
import warnings
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bcpmat import MaterialParameters
from bcpmat.effects import list_effects
from bcpmat.errors import BcpError
from bcpmat.params import BASE_PARAMETERS, ParameterError
from bcpmat.presets import table2
from fits import shpb
from fits.testset import MAX_TRUE_STRAIN, MODES, THERMAL_OPTIONS, TestSetError, load_testset

ROOT = Path(__file__).resolve().parents[1]
REC = ROOT / "data" / "external" / "pmma_minikolsky_lanl_hoppybar"


def fuzz(n: int):
    """The settings of every property: ``n`` examples (times the environment variable
    ``BCP_FUZZ_SCALE``, default 1, for a deeper local run), reproducible, no example database."""
    n = max(1, int(n * float(os.environ.get("BCP_FUZZ_SCALE", "1"))))
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


# =============================================================================== the property
def outcome(call):
    """``call()``'s result, or the library error it raised (checked); anything else propagates."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return call()
        except BcpError as exc:
            msg = str(exc).strip()
            assert msg, f"{type(exc).__name__} with an empty message"
            assert "\n" not in msg, f"{type(exc).__name__} message is not one line: {msg!r}"
            return exc
        except FileNotFoundError as exc:
            m = re.search(r"(/\S[^\n]*?) does not exist", str(exc))
            missing = exc.filename or (m.group(1) if m else None)
            assert missing is not None and not Path(missing).exists(), (
                f"FileNotFoundError for a path that exists (or names none): {exc}")
            return exc


def finite(x) -> bool:
    return bool(np.all(np.isfinite(np.asarray(x, float))))


# =============================================================================== nasty values
NASTY = ["", " ", "nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e400", "-1e400", "1e308",
         "-1e308", "1e-320", "0", "-0", "-1", "-1e-9", "1e30", "abc", "1,5", "1;5", '"', '"1"',
         "0x10", "1_0", "1e", "--1", "true", "None", "null", "\t", "\x00", "ü", "\ufeff1",
         "9" * 400, "1" * 5000, "compression", "Compression", " tension ", "adiabatic",
         "Auto", "partial", "shear", "c0.csv", "tests.csv", ".", "..", "/", "/etc/hostname",
         "../c0.csv", "missing.csv", "a\nb", "\r"]
# numbers at the edges: overflow in a unit conversion, subnormals, the strain limits
EDGE = ["1e308", "-1e308", "1.7976931348623157e308", "1e300", "3e302", "1e-320", "5e-324",
        "-0.0", "1e20", "4.99", "5.0", "5.0000001", "20.0000001", "0.9999999", "1", "148.4"]
nasty_cell = st.one_of(
    st.sampled_from(NASTY),
    st.sampled_from(NASTY),
    st.sampled_from(EDGE),
    st.sampled_from(EDGE),
    st.text(max_size=10),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30).map(str),
)


def mutate_bytes(data, raw: bytes) -> bytes:
    """A byte-level mutation of ``raw`` (truncation, insertion, deletion, BOM, encoding...)."""
    kind = data.draw(st.sampled_from(["truncate", "insert", "delete", "bom", "utf16", "crlf",
                                      "cr", "nul", "latin1", "flip"]))
    n = len(raw)
    if kind == "truncate":
        return raw[:data.draw(st.integers(0, n))]
    if kind == "insert":
        i = data.draw(st.integers(0, n))
        return raw[:i] + data.draw(st.binary(min_size=1, max_size=20)) + raw[i:]
    if kind == "delete":
        i = data.draw(st.integers(0, n))
        return raw[:i] + raw[i + data.draw(st.integers(1, 50)):]
    if kind == "bom":
        return b"\xef\xbb\xbf" + raw
    if kind == "utf16":
        return raw.decode("latin-1").encode("utf-16")
    if kind == "crlf":
        return raw.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")
    if kind == "cr":
        return raw.replace(b"\r\n", b"\n").replace(b"\n", b"\r")
    if kind == "nul":
        i = data.draw(st.integers(0, n))
        return raw[:i] + b"\x00" + raw[i:]
    if kind == "latin1":
        return raw + "\nTémpérature °C,ü\n".encode("latin-1")
    i = data.draw(st.integers(0, max(0, n - 1)))  # flip one byte
    return raw[:i] + bytes([(raw[i] ^ data.draw(st.integers(1, 255))) if n else 0]) + raw[i + 1:]


def csv_bytes(rows: list[list[str]], eol: str = "\n") -> bytes:
    return (eol.join(",".join(r) for r in rows) + eol).encode("utf-8", "surrogatepass")


def mutate_table(data, rows: list[list[str]], *, protect_header: bool = False) -> list[list[str]]:
    """A structural mutation of a CSV table (header = rows[0])."""
    rows = [list(r) for r in rows]
    kinds = ["cell", "drop_col", "dup_col", "dup_row", "swap_rows", "short_row", "long_row",
             "blank_line", "header_only", "drop_rows", "all_cells"]
    if not protect_header:
        kinds.append("rename")
    kind = data.draw(st.sampled_from(kinds))
    ncol = len(rows[0])
    if kind == "cell":
        i = data.draw(st.integers(1 if protect_header else 0, len(rows) - 1))
        j = data.draw(st.integers(0, len(rows[i]) - 1))
        rows[i][j] = data.draw(nasty_cell)
    elif kind == "rename":
        j = data.draw(st.integers(0, ncol - 1))
        rows[0][j] = data.draw(st.one_of(st.sampled_from(RENAMES + rows[0]), st.text(max_size=12)))
    elif kind == "drop_col":
        j = data.draw(st.integers(0, ncol - 1))
        rows = [r[:j] + r[j + 1:] for r in rows]
    elif kind == "dup_col":
        j = data.draw(st.integers(0, ncol - 1))
        rows = [r + [r[j]] if j < len(r) else r for r in rows]
    elif kind == "dup_row" and len(rows) > 1:
        i = data.draw(st.integers(1, len(rows) - 1))
        rows.insert(i, list(rows[i]))
    elif kind == "swap_rows" and len(rows) > 2:
        i = data.draw(st.integers(1, len(rows) - 2))
        rows[i], rows[i + 1] = rows[i + 1], rows[i]
    elif kind == "short_row":
        i = data.draw(st.integers(0, len(rows) - 1))
        rows[i] = rows[i][:-1]
    elif kind == "long_row":
        i = data.draw(st.integers(0, len(rows) - 1))
        rows[i] = rows[i] + [data.draw(nasty_cell)]
    elif kind == "blank_line":
        rows.insert(data.draw(st.integers(1, len(rows))), [""])
    elif kind == "header_only":
        rows = rows[:1]
    elif kind == "drop_rows":
        rows = rows[:data.draw(st.integers(1, len(rows)))]
    elif kind == "all_cells":  # one column entirely replaced
        j = data.draw(st.integers(0, ncol - 1))
        v = data.draw(nasty_cell)
        for r in rows[1:]:
            if j < len(r):
                r[j] = v
    return rows


# wrong units, spellings and names a user might write
RENAMES = ["true_stress_Pa", "true_stress_GPa", "true_stress_mpa", "True_Strain", "true_strain ",
           " true_strain", "true strain", "strain", "stress", "time_ms", "time_us", "time",
           "eng_strain", "eng_stress_MPa", "eng_stress_Pa", "point_weight", "weight",
           "test_id", "file", "mode", "thermal", "strain_rate", "strain_rate_1_per_ms",
           "temperature_C", "temperature_K", "source", "", "Unnamed: 0", "\ufefftest_id"]


# =============================================================================== test sets
@st.composite
def valid_testset(draw):
    """{file name: rows} of a valid test set (1-3 curves)."""
    files = {}
    manifest = [["test_id", "file", "mode", "strain_rate_1_per_s", "temperature_K", "thermal"]]
    opt_weight = draw(st.booleans())
    opt_source = draw(st.booleans())
    opt_meta = draw(st.booleans())
    if opt_weight:
        manifest[0].append("weight")
    if opt_source:
        manifest[0].append("source")
    if opt_meta:
        manifest[0].append("analysis")
    for k in range(draw(st.integers(1, 3))):
        mode = draw(st.sampled_from(MODES))
        n = draw(st.integers(2, 8))
        eng = mode != "shear" and draw(st.booleans())
        steps = draw(st.lists(st.floats(1e-4, 0.1), min_size=n - 1, max_size=n - 1))
        strain = np.concatenate([[0.0], np.cumsum(steps)])
        stress = draw(st.lists(st.floats(-5.0, 500.0), min_size=n, max_size=n))
        cols = {("eng_strain" if eng else "true_strain"): strain,
                ("eng_stress_MPa" if eng else "true_stress_MPa"): np.array(stress)}
        if draw(st.booleans()):
            cols["time_s"] = np.cumsum(draw(st.lists(st.floats(1e-9, 1.0), min_size=n,
                                                     max_size=n)))
        if draw(st.booleans()):
            cols["point_weight"] = np.array(draw(st.lists(st.floats(0, 1), min_size=n,
                                                          max_size=n)))
        if draw(st.booleans()):
            cols["note"] = np.array(draw(st.lists(st.floats(-1e3, 1e3), min_size=n, max_size=n)))
        names = list(cols)
        rows = [names] + [[repr(float(cols[c][i])) for c in names] for i in range(n)]
        files[f"c{k}.csv"] = rows
        row = [f"t{k}", f"c{k}.csv", mode, repr(draw(st.floats(1e-5, 1e5))),
               repr(draw(st.floats(1.0, 1000.0))), draw(st.sampled_from(THERMAL_OPTIONS))]
        if opt_weight:
            row.append(draw(st.sampled_from(["", "1", "0.5", "0", "2.0"])))
        if opt_source:
            row.append(draw(st.sampled_from(["", "lab A", "Duan 2001"])))
        if opt_meta:
            row.append(draw(st.sampled_from(["1-wave", "", "3"])))
        manifest.append(row)
    files["tests.csv"] = manifest
    return files


def check_testset(ts) -> None:
    """What the docs promise of a loaded set (docs/data.md sections 1, 2 and 5)."""
    assert len(ts) >= 1 and len(set(ts.ids)) == len(ts.ids)
    for c in ts:
        assert c.mode in MODES and c.thermal in THERMAL_OPTIONS
        assert math.isfinite(c.strain_rate_1_per_s) and c.strain_rate_1_per_s > 0
        assert math.isfinite(c.temperature_K) and c.temperature_K > 0
        assert math.isfinite(c.weight) and c.weight >= 0
        assert c.n_points >= 1 and c.true_stress_Pa.shape == c.true_strain.shape
        assert finite(c.true_strain) and finite(c.true_stress_Pa), c.test_id
        assert np.all(c.true_strain >= 0) and np.all(c.true_strain <= MAX_TRUE_STRAIN[c.mode])
        if c.time_s is not None:
            assert finite(c.time_s) and np.all(np.diff(c.time_s) > 0)
        if c.point_weight is not None:
            assert finite(c.point_weight) and np.all(c.point_weight >= 0)
        assert len(c.extra) == c.n_points


def write_files(folder: Path, files: dict) -> None:
    for name, content in files.items():
        (folder / name).write_bytes(content if isinstance(content, bytes) else csv_bytes(content))


def load_checked(folder: Path):
    res = outcome(lambda: load_testset(folder))
    if not isinstance(res, BaseException):
        check_testset(res)
    return res


@fuzz(100)
@given(valid_testset())
def test_valid_testsets_load(files):
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), files)
        res = outcome(lambda: load_testset(tmp))
        # only shear + engineering is refused, and the generator does not make it
        assert not isinstance(res, BaseException), res
        check_testset(res)


@fuzz(400)
@given(valid_testset(), st.data())
def test_testset_one_cell(files, data):
    """A valid set with one data cell of the manifest or of a curve file replaced (one cell in
    each of up to three files)."""
    for name in data.draw(st.lists(st.sampled_from(sorted(files)), min_size=1, max_size=3,
                                   unique=True)):
        rows = files[name]
        i = data.draw(st.integers(1, len(rows) - 1))
        j = data.draw(st.integers(0, len(rows[0]) - 1))
        rows[i][j] = data.draw(nasty_cell)
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), files)
        load_checked(Path(tmp))


@fuzz(250)
@given(valid_testset(), st.data())
def test_testset_column_renamed(files, data):
    """A valid set with one column name of the manifest or of a curve file changed."""
    name = data.draw(st.sampled_from(sorted(files)))
    header = files[name][0]
    j = data.draw(st.integers(0, len(header) - 1))
    header[j] = data.draw(st.one_of(st.sampled_from(RENAMES), st.sampled_from(header),
                                    st.text(max_size=12)))
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), files)
        load_checked(Path(tmp))


@fuzz(400)
@given(valid_testset(), st.data())
def test_testset_structured_mutations(files, data):
    """One structural or byte-level mutation of one file of a valid set."""
    name = data.draw(st.sampled_from(sorted(files)))
    what = data.draw(st.sampled_from(["table", "table", "table", "bytes", "delete", "empty",
                                      "random", "two"]))
    if what == "table":
        files[name] = mutate_table(data, files[name])
    elif what == "bytes":
        files[name] = mutate_bytes(data, csv_bytes(files[name]))
    elif what == "delete":
        del files[name]
    elif what == "empty":
        files[name] = b""
    elif what == "random":
        files[name] = data.draw(st.binary(max_size=300))
    else:  # two table mutations, possibly in two files
        files[name] = mutate_table(data, files[name])
        other = data.draw(st.sampled_from(sorted(files)))
        files[other] = mutate_table(data, files[other])
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), files)
        load_checked(Path(tmp))


@fuzz(200)
@given(st.binary(max_size=400), st.binary(max_size=400),
       st.sampled_from(["c0.csv", "", "tests.csv", "sub/c.csv"]))
def test_testset_random_bytes(manifest, curve, curve_name):
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "tests.csv").write_bytes(manifest)
        if curve_name:
            p = Path(tmp) / curve_name
            p.parent.mkdir(exist_ok=True)
            if curve_name != "tests.csv":
                p.write_bytes(curve)
        load_checked(Path(tmp))


@fuzz(250)
@given(st.lists(st.lists(nasty_cell, min_size=1, max_size=7), min_size=1, max_size=5),
       st.lists(st.lists(nasty_cell, min_size=1, max_size=4), min_size=1, max_size=6),
       st.booleans())
def test_testset_random_tables(manifest_rows, curve_rows, real_header):
    """Random cells, optionally under the real header names."""
    if real_header:
        manifest_rows[0] = ["test_id", "file", "mode", "strain_rate_1_per_s", "temperature_K",
                            "thermal", "weight"][:max(6, len(manifest_rows[0]))]
        curve_rows[0] = ["true_strain", "true_stress_MPa", "time_s", "point_weight"][
            :max(2, len(curve_rows[0]))]
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), {"tests.csv": manifest_rows, "c0.csv": curve_rows})
        load_checked(Path(tmp))


def test_testset_missing_folder(tmp_path):
    res = outcome(lambda: load_testset(tmp_path / "nothing"))
    assert isinstance(res, BcpError) and "not found" in str(res)


# =============================================================================== parameters
EFFECTS = {e.name: [p.name for p in e.parameters] for e in list_effects()}
BASE = [p.name for p in BASE_PARAMETERS]
UNITS = ["Pa", "kPa", "MPa", "Mpa", "mpa", "GPa", "K", "", "-", "1", "1/s", "kg/m^3", "g/cm^3",
         "J/(kg K)", "psi", "degC", None, 5, True, [], {}]

json_scalar = st.one_of(st.none(), st.booleans(),
                        st.floats(allow_nan=True, allow_infinity=True),
                        st.integers(min_value=-10 ** 20, max_value=10 ** 20),
                        st.text(max_size=8), st.sampled_from(NASTY))
json_value = st.recursive(json_scalar,
                          lambda kids: st.one_of(st.lists(kids, max_size=4),
                                                 st.dictionaries(st.text(max_size=6), kids,
                                                                 max_size=4)),
                          max_leaves=12)
number_like = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                        st.integers(min_value=-10 ** 20, max_value=10 ** 20),
                        st.sampled_from([0, -1, 1e308, -1e308, 1e-320, 1e9, 1148, 0.5]),
                        st.sampled_from(NASTY))
param_raw = st.one_of(
    number_like,
    json_value,
    st.fixed_dictionaries({"value": number_like}, optional={"unit": st.sampled_from(UNITS),
                                                            "doc": json_scalar}),
    st.fixed_dictionaries({"unit": st.sampled_from(UNITS)}),
)


@st.composite
def junk_effect(draw):
    kind = draw(st.sampled_from(["known", "known", "unknown", "value", "tuple"]))
    if kind == "value":
        return draw(json_value)
    if kind == "tuple":
        return draw(st.lists(json_value, max_size=3))
    name = (draw(st.sampled_from(sorted(EFFECTS))) if kind == "known"
            else draw(st.one_of(st.text(max_size=8), json_scalar)))
    e = {"name": name}
    pnames = EFFECTS.get(name, []) if isinstance(name, str) else []
    if draw(st.booleans()):
        keys = st.one_of(st.sampled_from(pnames + BASE[:2]), st.text(max_size=6)) if pnames \
            else st.text(max_size=6)
        e["parameters"] = draw(st.one_of(st.dictionaries(keys, param_raw, max_size=3),
                                         json_value))
    if draw(st.integers(0, 4)) == 0:
        e["file"] = draw(st.one_of(st.sampled_from(["", ".", "missing_effects.py",
                                                    "/nonexistent/x.py"]), json_scalar))
    return e


@lru_cache(maxsize=1)
def preset_dict_text() -> str:
    return json.dumps(table2().to_dict())


def check_params(p) -> None:
    assert isinstance(p, MaterialParameters)
    specs = {s.name: s for s in BASE_PARAMETERS}
    assert set(p.values) == set(specs)
    for k, v in p.values.items():
        assert isinstance(v, float) and math.isfinite(v), (k, v)
        specs[k].check(v)
    for e in p.effects:
        assert e["name"] in EFFECTS
        assert all(isinstance(v, float) and math.isfinite(v) for v in e["parameters"].values())


def from_json_checked(text: str | bytes):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "p.json"
        path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8", "surrogatepass"))
        res = outcome(lambda: MaterialParameters.from_json(path))
    if not isinstance(res, BaseException):
        check_params(res)
    return res


@fuzz(150)
@given(st.binary(max_size=300))
def test_params_random_bytes(raw):
    from_json_checked(raw)


@fuzz(200)
@given(json_value)
def test_params_random_json(value):
    from_json_checked(json.dumps(value))


@fuzz(700)
@given(st.data())
def test_params_structured_mutations(data):
    """The Table 2 preset file with one or two things changed."""
    d = json.loads(preset_dict_text())
    for _ in range(data.draw(st.integers(1, 2))):
        kind = data.draw(st.sampled_from(["value", "value", "value", "delete", "unknown",
                                          "parameters", "effects", "effects", "name", "doc",
                                          "text"]))
        params = d.get("parameters") if isinstance(d, dict) else None
        if kind == "value" and isinstance(params, dict) and params:
            k = data.draw(st.sampled_from(sorted(params)))
            params[k] = data.draw(param_raw)
        elif kind == "delete" and isinstance(params, dict) and params:
            del params[data.draw(st.sampled_from(sorted(params)))]
        elif kind == "unknown" and isinstance(params, dict):
            params[data.draw(st.one_of(st.text(max_size=8),
                                       st.sampled_from(["Mu_I", "mu_i", "alpha_N", "a_N"])))] = \
                data.draw(param_raw)
        elif kind == "parameters" and isinstance(d, dict):
            d["parameters"] = data.draw(json_value)
        elif kind == "effects" and isinstance(d, dict):
            d["effects"] = data.draw(st.one_of(st.lists(junk_effect(), max_size=3), json_value))
        elif kind in ("name", "doc") and isinstance(d, dict):
            d[data.draw(st.sampled_from(["name", "notes", "format"]))] = data.draw(json_value)
        elif kind == "text":
            d = data.draw(st.one_of(json_value, st.just([d]), st.just(None)))
    text = json.dumps(d)  # NaN/Infinity are written as the JSON extensions Python reads
    if data.draw(st.integers(0, 5)) == 0:
        text = mutate_bytes(data, text.encode()).decode("latin-1")
    from_json_checked(text)


# =============================================================================== SHPB record
MINI_ROWS = (8000, 12500)  # 36 us around the incident pulse (t = -16 .. +20 us)


@lru_cache(maxsize=1)
def mini_record() -> dict[str, bytes]:
    """The real PMMA record cut to 4500 samples around the incident pulse (header fields of
    columns 1-3 kept on the first rows), and the real sheet."""
    out = {}
    for ch in (1, 2, 3, 4):
        name = f"180303_171828_Ch{ch}.csv"
        lines = (REC / name).read_bytes().split(b"\r\n")
        a, b = MINI_ROWS
        head = [b",".join(lines[i].split(b",")[:3] + lines[a + i].split(b",")[3:])
                for i in range(6)]
        out[name] = b"\r\n".join(head + lines[a + 6:b]) + b"\r\n"
    out["PMMA_13_Input.dat"] = (REC / "PMMA_13_Input.dat").read_bytes()
    return out


def check_setup(s) -> None:
    for bar in (s.incident, s.transmitted):
        for v in (bar.E_Pa, bar.rho_kg_per_m3, bar.c0_m_per_s, bar.area_m2, bar.gauge_distance_m,
                  bar.gauge_factor, bar.gain, bar.excitation_V):
            assert math.isfinite(v) and v > 0, bar
        assert -1 < bar.nu < 0.5, bar
    assert math.isfinite(s.specimen.length_m) and s.specimen.length_m > 0
    assert math.isfinite(s.specimen.area_m2) and s.specimen.area_m2 > 0
    assert math.isfinite(s.temperature_K) and s.temperature_K > 0


def check_scope(tv) -> None:
    t, v = tv
    assert t.ndim == 1 and t.shape == v.shape and t.size >= 2
    assert finite(t) and finite(v) and np.all(np.diff(t) > 0)


def check_record(r) -> None:
    assert isinstance(r, shpb.ShpbRecord)
    check_setup(r.setup)
    check_scope((r.time_s, r.incident_bar))
    assert r.transmitted_bar.shape == r.time_s.shape and finite(r.transmitted_bar)
    assert math.isfinite(r.noise_incident) and math.isfinite(r.noise_transmitted)
    a, b = r.baseline_window_s
    assert math.isfinite(a) and math.isfinite(b) and a < b


SHEET_KEYS = ["Incident Bar Young's Modulus (GPa)", "Incident Bar Density (g/cm^3)",
              "Incident Bar Longitudinal Sound Speed (m/s)", "Incident Bar Poisson Ratio",
              "Incident Bar Diameter (mm)", "Incident Bar Strain Gage Location (mm)",
              "Incident Bar Calibrated Gage Factor", "Incident Bar Excitation Voltage (V)",
              "Incident Bar Calibrated Gain", "Transmitted Bar Poisson Ratio",
              "Transmitted Bar Calibrated Gage Factor", "Transmitted Bar Diameter (mm)",
              "Transmitted Bar Strain Gage Location (mm)", "Incident/Reflected Bar Gain",
              "Transmitted Bar Gain", "Initial Sample Length (mm)",
              "Initial Sample Diameter (mm)", "d1", "d2", "Test Temperature (\xb0C)",
              "Test Loading"]


def mutate_sheet(data, raw: bytes) -> bytes:
    lines = raw.decode("latin-1").split("\r\n")
    kind = data.draw(st.sampled_from(["value", "value", "value", "value", "delete", "rename",
                                      "shadow", "bytes", "random"]))
    keyed = [i for i, ln in enumerate(lines) if "\t" in ln and ln.split("\t")[1].strip()]
    important = [i for i in keyed if lines[i].split("\t")[0] in SHEET_KEYS]
    pick = st.sampled_from(important) if data.draw(st.booleans()) else st.sampled_from(keyed)
    if kind == "value":
        i = data.draw(pick)
        parts = lines[i].split("\t")
        parts[1] = data.draw(nasty_cell)
        lines[i] = "\t".join(parts)
    elif kind == "delete":
        del lines[data.draw(pick)]
    elif kind == "rename":
        i = data.draw(pick)
        parts = lines[i].split("\t")
        parts[0] = data.draw(st.one_of(st.just(parts[0].upper()), st.just(parts[0] + " "),
                                       st.just(parts[0].replace("(mm)", "(m)")),
                                       st.text(max_size=10)))
        lines[i] = "\t".join(parts)
    elif kind == "shadow":  # the same key earlier in the sheet with another value wins
        i = data.draw(pick)
        lines.insert(0, lines[i].split("\t")[0] + "\t" + data.draw(nasty_cell))
    elif kind == "bytes":
        return mutate_bytes(data, raw)
    else:
        return data.draw(st.binary(max_size=300))
    return "\r\n".join(lines).encode("latin-1", "replace")


def mutate_scope(data, raw: bytes) -> bytes:
    kind = data.draw(st.sampled_from(["cell", "cell", "cell", "rows", "bytes", "short",
                                      "one_row", "empty", "random", "drop_cols"]))
    lines = raw.split(b"\r\n")
    if kind == "cell":
        i = data.draw(st.integers(0, len(lines) - 2))
        parts = lines[i].split(b",")
        j = data.draw(st.sampled_from([3, 4, 3, 4, 0, 1, 2]))
        if j < len(parts):
            parts[j] = data.draw(nasty_cell).encode("utf-8", "surrogatepass")
        lines[i] = b",".join(parts)
    elif kind == "rows":  # swap or duplicate a row: time not increasing
        i = data.draw(st.integers(0, len(lines) - 3))
        if data.draw(st.booleans()):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        else:
            lines.insert(i, lines[i])
    elif kind == "bytes":
        return mutate_bytes(data, raw)
    elif kind == "short":
        lines = lines[:data.draw(st.integers(0, 30))]
    elif kind == "one_row":
        lines = lines[data.draw(st.integers(0, 10)):][:1]
    elif kind == "empty":
        return data.draw(st.sampled_from([b"", b"\r\n", b",,,,\r\n", b"\xef\xbb\xbf"]))
    elif kind == "random":
        return data.draw(st.binary(max_size=300))
    else:
        j = data.draw(st.integers(0, 4))
        lines = [b",".join(ln.split(b",")[:j]) for ln in lines]
    return b"\r\n".join(lines)


@lru_cache(maxsize=1)
def small_scope() -> bytes:
    lines = mini_record()["180303_171828_Ch1.csv"].split(b"\r\n")
    return b"\r\n".join(lines[:400]) + b"\r\n"


def test_mini_record_is_valid():
    """The fuzzers' starting point loads: the mutations start from a valid record."""
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), mini_record())
        rec = shpb.load_record(tmp)
    check_record(rec)
    assert rec.time_s.size == MINI_ROWS[1] - MINI_ROWS[0]


@fuzz(500)
@given(st.data())
def test_input_sheet_mutations(data):
    raw = mutate_sheet(data, mini_record()["PMMA_13_Input.dat"])
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "PMMA_13_Input.dat"
        path.write_bytes(raw)
        res = outcome(lambda: shpb.read_input_sheet(path))
    if not isinstance(res, BaseException):
        check_setup(res)


@fuzz(400)
@given(st.data())
def test_scope_csv_mutations(data):
    raw = mutate_scope(data, small_scope())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "x_Ch1.csv"
        path.write_bytes(raw)
        res = outcome(lambda: shpb.read_scope_csv(path))
    if not isinstance(res, BaseException):
        check_scope(res)


CHANNELS_I = [(1, 2), (1, 2), (2, 1), (1,), (1, 1), (1, 2, 3), (5,), (0,), ()]
CHANNELS_T = [(3, 4), (3, 4), (4,), (3, 3), (6,), ()]


@fuzz(250)
@given(st.data())
def test_load_record_mutations(data):
    files = dict(mini_record())
    chans = [f"180303_171828_Ch{c}.csv" for c in (1, 2, 3, 4)]
    kind = data.draw(st.sampled_from(["scope", "scope", "sheet", "sheet", "delete", "extra",
                                      "length", "none", "args"]))
    if kind == "scope":
        name = data.draw(st.sampled_from(chans))
        files[name] = mutate_scope(data, files[name])
    elif kind == "sheet":
        files["PMMA_13_Input.dat"] = mutate_sheet(data, files["PMMA_13_Input.dat"])
    elif kind == "delete":
        del files[data.draw(st.sampled_from(sorted(files)))]
    elif kind == "extra":  # a second file for one channel, or a second sheet
        name = data.draw(st.sampled_from(sorted(files)))
        files["copy_" + name if name.endswith(".csv") else "A_Input_copy.dat"] = files[name]
    elif kind == "length":  # one channel shorter, or its times shifted
        name = data.draw(st.sampled_from(chans))
        lines = files[name].split(b"\r\n")
        files[name] = b"\r\n".join(lines[:data.draw(st.integers(1, len(lines)))])
    kwargs = {}
    if kind == "args" or data.draw(st.integers(0, 3)) == 0:
        kwargs = dict(incident_channels=data.draw(st.sampled_from(CHANNELS_I)),
                      transmitted_channels=data.draw(st.sampled_from(CHANNELS_T)),
                      polarity=data.draw(st.sampled_from([1.0, -1.0])))
        if data.draw(st.booleans()):
            a = data.draw(st.floats(-2e-5, 2e-5))
            kwargs["baseline_window_s"] = (a, a + data.draw(st.floats(-1e-6, 2e-5)))
    with tempfile.TemporaryDirectory() as tmp:
        write_files(Path(tmp), files)
        res = outcome(lambda: shpb.load_record(tmp, **kwargs))
    if not isinstance(res, BaseException):
        check_record(res)


def test_load_record_missing_folder(tmp_path):
    res = outcome(lambda: shpb.load_record(tmp_path / "none"))
    assert isinstance(res, shpb.ShpbError) and "not found" in str(res)


# =============================================================================== regressions
# Plain tests of the reader bugs the fuzzing found (each was a non-library exception or an
# invalid result before the fix).
def _write_set(folder: Path, curve: bytes, manifest: bytes | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tests.csv").write_bytes(manifest if manifest is not None else (
        b"test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal\n"
        b"t0,c0.csv,compression,1.0,300,isothermal\n"))
    (folder / "c0.csv").write_bytes(curve)
    return folder


def _raises(cls, call, *words):
    with pytest.raises(cls) as info:
        call()
    msg = str(info.value)
    assert msg.strip() and "\n" not in msg.strip(), msg
    for w in words:
        assert w in msg, (w, msg)
    return info.value


# ---- test sets
def test_testset_not_utf8_names_file_and_row(tmp_path):
    """Was a UnicodeDecodeError from pandas."""
    f = _write_set(tmp_path, b"true_strain,true_stress_MPa\n0,1\n0.1,\x80\n")
    e = _raises(TestSetError, lambda: load_testset(f), "c0.csv", "row 3", "UTF-8", "0x80")
    assert e.row == 3


def test_testset_ragged_row_message_is_one_line(tmp_path):
    """Was a multi-line message (pandas' own, ending in a newline) without the row."""
    f = _write_set(tmp_path, b"true_strain,true_stress_MPa\n0,1\n0.1,2,3\n0.2,3\n")
    e = _raises(TestSetError, lambda: load_testset(f), "c0.csv", "row 3", "not a valid CSV")
    assert e.row == 3


def test_testset_every_row_one_field_too_many(tmp_path):
    """Was silently misread: pandas took the first column as the index and shifted the others
    (strain read from the stress column)."""
    f = _write_set(tmp_path, b"true_strain,true_stress_MPa\n0,1,2\n0.1,3,4\n")
    e = _raises(TestSetError, lambda: load_testset(f), "c0.csv", "row 2", "3 fields",
                "header has 2")
    assert e.row == 2


def test_testset_field_longer_than_csv_limit(tmp_path):
    """Was a _csv.Error (field larger than field limit) from the header check."""
    f = _write_set(tmp_path, b"true_strain," + b"x" * 200_000 + b"\n0,1\n")
    _raises(TestSetError, lambda: load_testset(f), "c0.csv", "not a valid CSV")


def test_testset_curve_file_name_too_long(tmp_path):
    """Was an OSError (ENAMETOOLONG) from Path.is_file()."""
    f = _write_set(tmp_path, b"true_strain,true_stress_MPa\n0,1\n", manifest=(
        b"test_id,file,mode,strain_rate_1_per_s,temperature_K,thermal\n"
        b"t0," + b"9" * 400 + b",compression,1.0,300,isothermal\n"))
    e = _raises(TestSetError, lambda: load_testset(f), "tests.csv", "row 2", "'file'",
                "not found")
    assert e.column == "file"


@pytest.mark.parametrize("cols,value", [("true_strain,true_stress_MPa", "1e308"),
                                        ("eng_strain,eng_stress_MPa", "-1.7e308")])
def test_testset_stress_overflowing_in_pa(tmp_path, cols, value):
    """Was accepted: 1e308 MPa is finite, but the curve held true_stress_Pa = inf."""
    f = _write_set(tmp_path, f"{cols}\n0,1\n0.1,{value}\n".encode())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        e = _raises(TestSetError, lambda: load_testset(f), "c0.csv", "row 3", "MPa",
                    "too large")
    assert e.column == cols.split(",")[1]


# ---- parameter files
def _param_file(tmp_path, content) -> Path:
    p = tmp_path / "p.json"
    p.write_bytes(content if isinstance(content, bytes) else content.encode())
    return p


def test_params_not_utf8(tmp_path):
    """Was a UnicodeDecodeError from Path.read_text()."""
    p = _param_file(tmp_path, b'{"parameters": {}, "name": "\xff"}')
    _raises(ParameterError, lambda: MaterialParameters.from_json(p), "p.json", "UTF-8")


def test_params_bom_is_accepted(tmp_path):
    """A UTF-8 byte-order mark (Windows editors) is read, like the test-set loader does."""
    p = _param_file(tmp_path, b"\xef\xbb\xbf" + preset_dict_text().encode())
    assert MaterialParameters.from_json(p).values == table2().values


@pytest.mark.parametrize("doc", ["[1, 2]", "5", "null", '"text"'])
def test_params_document_not_an_object(tmp_path, doc):
    """Was an AttributeError ('list' object has no attribute 'get') or TypeError."""
    p = _param_file(tmp_path, doc)
    _raises(ParameterError, lambda: MaterialParameters.from_json(p), "p.json", "JSON object")


@pytest.mark.parametrize("effects", ["null", "5", '{"name": "x"}'])
def test_params_effects_not_a_list(tmp_path, effects):
    """Was a TypeError ('NoneType' object is not iterable) or an effect made of a dict's keys."""
    d = preset_dict_text()[:-1] + f', "effects": {effects}}}'
    p = _param_file(tmp_path, d)
    _raises(ParameterError, lambda: MaterialParameters.from_json(p), "p.json", "'effects'",
            "list")


def test_params_effect_file_not_a_string(tmp_path):
    """Was a TypeError from Path(True)."""
    d = preset_dict_text()[:-1] + ', "effects": [{"name": "network_temperature", "file": true}]}'
    p = _param_file(tmp_path, d)
    _raises(ParameterError, lambda: MaterialParameters.from_json(p), "p.json",
            "network_temperature", "'file'", "True")


@pytest.mark.parametrize("text", ['{"parameters": {"mu_I": ' + "1" * 5000 + "}}",
                                  "[" * 100_000 + "]" * 100_000])
def test_params_json_beyond_the_parser_limits(tmp_path, text):
    """Were a ValueError (integer string conversion limit) and a RecursionError."""
    p = _param_file(tmp_path, text)
    _raises(ParameterError, lambda: MaterialParameters.from_json(p), "p.json", "not valid JSON")


# ---- SHPB record
def _sheet_with(tmp_path, key: str, value: str) -> Path:
    lines = mini_record()["PMMA_13_Input.dat"].decode("latin-1").split("\r\n")
    hit = [i for i, ln in enumerate(lines) if ln.split("\t")[0] == key]
    assert hit, key
    parts = lines[hit[0]].split("\t")
    parts[1] = value
    lines[hit[0]] = "\t".join(parts)
    p = tmp_path / "PMMA_13_Input.dat"
    p.write_bytes("\r\n".join(lines).encode("latin-1"))
    return p


@pytest.mark.parametrize("key,value,was", [
    ("Incident Bar Poisson Ratio", "nan", "accepted: nu = nan"),
    ("Transmitted Bar Young's Modulus (GPa)", "nan", "accepted: E = nan (NaN passes the c0 check)"),
    ("Initial Sample Length (mm)", "nan", "accepted: length = nan"),
    ("Incident Bar Longitudinal Sound Speed (m/s)", "0", "ZeroDivisionError"),
    ("Incident Bar Density (g/cm^3)", "0", "ZeroDivisionError"),
    ("Incident Bar Young's Modulus (GPa)", "-71.7", "ValueError: math domain error"),
    ("Incident Bar Young's Modulus (GPa)", "-inf", "ValueError: math domain error"),
    ("Transmitted Bar Calibrated Gage Factor", "0", "accepted: strain = inf"),
    ("Incident/Reflected Bar Gain", "-100", "accepted: negative gain"),
    ("Incident Bar Poisson Ratio", "0.5", "accepted: nu = 0.5 (the dispersion divides by 1-2nu)"),
    ("Initial Sample Length (mm)", "-1.47", "accepted: negative specimen length"),
    ("d1", "0", "accepted: zero specimen area"),
    ("Test Temperature (\xbaC)", "-300", "accepted: temperature below 0 K"),
])
def test_sheet_value_out_of_range(tmp_path, key, value, was):
    p = _sheet_with(tmp_path, key, value)
    _raises(shpb.ShpbError, lambda: shpb.read_input_sheet(p), "PMMA_13_Input.dat", repr(key),
            repr(value))


def test_sheet_diameter_overflowing_the_area(tmp_path):
    """Was accepted: a finite 1e200 mm diameter gave an infinite bar area."""
    p = _sheet_with(tmp_path, "Incident Bar Diameter (mm)", "1e200")
    _raises(shpb.ShpbError, lambda: shpb.read_input_sheet(p), "PMMA_13_Input.dat",
            "Incident Bar", "area")


@pytest.mark.parametrize("content", [b"", b"\r\n", b'"Record Length",1,"Points",-8e-5,0.1\r\n'])
def test_scope_file_without_two_samples(tmp_path, content):
    """Was returned as a 0- or 1-sample record; load_record then raised an IndexError
    (t[1] - t[0])."""
    p = tmp_path / "x_Ch1.csv"
    p.write_bytes(content)
    _raises(shpb.ShpbError, lambda: shpb.read_scope_csv(p), "x_Ch1.csv", "at least 2")


def test_load_record_with_an_empty_channel_list(tmp_path):
    """Was an IndexError (incident_channels[0]) or a 'scalar' IndexError (mean of nothing)."""
    write_files(tmp_path, mini_record())
    _raises(shpb.ShpbError, lambda: shpb.load_record(tmp_path, incident_channels=()),
            "incident")
    _raises(shpb.ShpbError, lambda: shpb.load_record(tmp_path, transmitted_channels=()),
            "transmitted")


def test_uneven_scope_sampling_is_an_error(tmp_path):
    """The reduction assumes one sampling interval: an uneven time base is rejected with the row."""
    import numpy as np
    import pytest
    from fits.shpb import ShpbError, read_scope_csv
    t = np.arange(50) * 8e-9
    t[30:] += 4e-9
    lines = [f",,,{ti:.9e},{0.01 * i:.6f}" for i, ti in enumerate(t)]
    p = tmp_path / "x_Ch1.csv"
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(ShpbError, match="uneven sampling at row 31"):
        read_scope_csv(p)
