"""Property tests of the trial loader: any mutation of a valid trial folder loads as a valid
``Trial`` or raises ``TrialFormatError`` naming the file (and the column and row where they
apply); never another exception.

Mutations: bytes flipped, inserted or deleted; files truncated; CSV columns dropped, reordered,
renamed or given another unit suffix; cells set to NaN/inf/empty/huge/garbage; time made
non-monotone; ``trial.toml`` keys deleted, added or given values of any type. Budgets: the
hypothesis profiles of ``tests/conftest.py``.
"""

from __future__ import annotations

import csv
import io
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import given, strategies as st

import frogtongue
from frogtongue import TrialFormatError
from frogtongue.trial import EMG_CSV, KINEMATICS_CSV, TRIAL_TOML, reference_folder

FILES = (TRIAL_TOML, KINEMATICS_CSV, EMG_CSV)
# The first shipped trial: every file kind (metadata, kinematics with every optional column, EMG).
SOURCE = sorted(p for p in reference_folder().iterdir() if (p / EMG_CSV).is_file())[0]
ORIGINAL = {name: (SOURCE / name).read_bytes() for name in FILES}

CELLS = ["", " ", "nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e308", "-1e308", "1e400", "-1e999", "1e-400",
         "5e-324", "0", "-0", "1,5", "abc", "0x10", "1e", "--1", "1.2.3", "9" * 400, "١٢", "\x00"]
SUFFIXES = ["mm", "cm", "m", "deg", "rad", "s", "v", "env", "xx", "", "MM", "mm ", "_mm"]
TOML_VALUES = st.one_of(
    st.integers(min_value=-(10**400), max_value=10**400), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8), st.booleans(), st.lists(st.integers(-3, 3), max_size=3), st.just(None),
)


def toml_literal(v) -> str:
    if v is None:
        return "{}"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return '"' + v.encode("unicode_escape").decode("ascii").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(str(x) for x in v) + "]"
    return str(v)


def parse_csv(data: bytes) -> list:
    return list(csv.reader(io.StringIO(data.decode("utf-8"), newline="")))


def write_csv(rows: list) -> bytes:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    return out.getvalue().encode("utf-8")


@st.composite
def mutation(draw):
    """One mutation: (kind, file, function of the file's bytes -> new bytes)."""
    kind = draw(st.sampled_from(["bytes", "truncate", "drop", "reorder", "rename", "suffix", "cell", "time",
                                 "toml_value", "toml_delete", "toml_extra"]))
    if kind.startswith("toml"):
        name = TRIAL_TOML
    elif kind in ("bytes", "truncate"):
        name = draw(st.sampled_from(FILES))
    else:
        name = draw(st.sampled_from([KINEMATICS_CSV, EMG_CSV]))
    if kind == "bytes":
        edits = draw(st.lists(st.tuples(st.floats(0, 1), st.sampled_from(["flip", "insert", "delete"]),
                                        st.integers(0, 255)), min_size=1, max_size=6))

        def f(b: bytes) -> bytes:
            a = bytearray(b)
            for where, op, byte in edits:
                i = min(int(where * len(a)), max(len(a) - 1, 0))
                if op == "insert":
                    a.insert(i, byte)
                elif a and op == "flip":
                    a[i] ^= byte or 1
                elif a:
                    del a[i]
            return bytes(a)
    elif kind == "truncate":
        cut = draw(st.floats(0, 1))

        def f(b: bytes) -> bytes:
            return b[: int(cut * len(b))]
    elif kind.startswith("toml"):
        key = draw(st.sampled_from(["id", "species", "individual", "body_mass_g", "frame_rate_hz", "emg_rate_hz",
                                    "kind", "generator", "seed", "notes", "parameters"]))
        value = draw(TOML_VALUES)

        def f(b: bytes) -> bytes:
            lines = b.decode("utf-8").split("\n")
            hits = [i for i, ln in enumerate(lines) if ln.split("=", 1)[0].strip() == key]
            if kind == "toml_extra":
                return (f"extra_{key} = {toml_literal(value)}\n" + "\n".join(lines)).encode("utf-8")
            if not hits:
                return b
            if kind == "toml_delete":
                del lines[hits[0]]
            else:
                lines[hits[0]] = f"{key} = {toml_literal(value)}"
            return "\n".join(lines).encode("utf-8")
    else:
        j = draw(st.integers(0, 20))
        k = draw(st.integers(0, 20))
        r = draw(st.integers(1, 40))
        cell = draw(st.sampled_from(CELLS) | st.floats(allow_nan=False).map(repr))
        suffix = draw(st.sampled_from(SUFFIXES))
        newname = draw(st.text(min_size=0, max_size=12))
        perm_seed = draw(st.integers(0, 2**32 - 1))

        def f(b: bytes) -> bytes:
            rows = parse_csv(b)
            width = len(rows[0])
            c = j % width
            if kind == "drop":
                rows = [row[:c] + row[c + 1:] for row in rows]
            elif kind == "reorder":
                perm = np.random.default_rng(perm_seed).permutation(width)
                rows = [[row[p] for p in perm] for row in rows]
            elif kind == "rename":
                rows[0][c] = newname
            elif kind == "suffix":
                q, _, _u = rows[0][c].rpartition("_")
                rows[0][c] = f"{q}_{suffix}" if q else suffix
            elif kind == "cell":
                rows[r % len(rows[1:]) + 1][c] = cell
            else:  # time: swap two time cells, or repeat one
                a, bb = r % (len(rows) - 1) + 1, k % (len(rows) - 1) + 1
                t = rows[0].index("time_s")
                rows[a][t], rows[bb][t] = rows[bb][t], rows[a][t] if a != bb else rows[a - 1 if a > 1 else 2][t]
            return write_csv(rows)
    return kind, name, f


def load_mutated(mutations) -> tuple:
    """Write the source trial with the mutations applied to a fresh folder and load it."""
    folder = Path(tempfile.mkdtemp(prefix="ft_prop_"))
    try:
        data = dict(ORIGINAL)
        for _kind, name, f in mutations:
            try:
                data[name] = f(data[name])
            except (UnicodeDecodeError, IndexError, ValueError, csv.Error):
                pass  # an earlier byte mutation made the file unreadable for this one: keep it
        for name, b in data.items():
            (folder / name).write_bytes(b)
        try:
            return frogtongue.load_trial(folder), folder, data
        except TrialFormatError as exc:
            return exc, folder, data
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def check_valid_trial(t: frogtongue.Trial) -> None:
    assert np.all(np.isfinite(t.time_s)) and np.all(np.diff(t.time_s) > 0)
    for a in (t.gape_rad, t.jaw_tip_xy_m, t.tongue_tip_xy_m, t.upper_jaw_tip_xy_m, t.prey_xy_m):
        if a is not None:
            assert not np.isinf(a).any()
    for v in t.emg.values():
        assert np.all(np.isfinite(v))


def check_error(e: TrialFormatError, folder: Path, data: dict) -> None:
    assert e.file is not None, str(e)
    assert Path(e.file).parent == folder or Path(e.file) == folder, e.file
    assert str(e).startswith(e.file), str(e)
    assert "np.float64" not in str(e) and "np.int" not in str(e), str(e)
    name = Path(e.file).name
    if e.row is not None:
        assert e.row >= 1
    if e.column is not None and name in (KINEMATICS_CSV, EMG_CSV) and e.reason != "missing required column":
        try:
            header = [h.strip() for h in parse_csv(data[name])[0]]
        except (UnicodeDecodeError, IndexError, csv.Error):
            return
        assert e.column in header or e.column.endswith("_mm"), (e.column, header)


@given(st.lists(mutation(), min_size=1, max_size=3))
def test_any_mutation_of_a_trial_folder_loads_or_names_the_fault(mutations):
    result, folder, data = load_mutated(mutations)
    if isinstance(result, TrialFormatError):
        check_error(result, folder, data)
    else:
        check_valid_trial(result)


@given(st.sampled_from([KINEMATICS_CSV, EMG_CSV]), st.integers(0, 20), st.integers(1, 30),
       st.sampled_from(["nan", "inf", "-inf", "1e400", "-1e999", "abc", "1,5", "0x10"]))
def test_a_bad_cell_is_reported_at_its_file_column_and_row(name, j, r, cell):
    rows = parse_csv(ORIGINAL[name])
    c = j % len(rows[0])
    row = r % (len(rows) - 1) + 1
    rows[row][c] = cell
    result, folder, _ = load_mutated([("cell", name, lambda b: write_csv(rows))])
    assert isinstance(result, TrialFormatError), cell
    assert (Path(result.file).name, result.column, result.row) == (name, rows[0][c], row), str(result)
    if cell.lstrip("-") in ("nan", "inf", "1e400", "1e999"):
        assert "must be finite" in str(result), str(result)


def test_decreasing_time_is_reported_with_plain_numbers():
    rows = parse_csv(ORIGINAL[KINEMATICS_CSV])
    rows[2][0] = "-99.0"
    result, _, _ = load_mutated([("time", KINEMATICS_CSV, lambda b: write_csv(rows))])
    assert isinstance(result, TrialFormatError)
    assert (result.column, result.row) == ("time_s", 2)
    assert f"decreasing time -99.0 after {float(rows[1][0])!r}" in str(result), str(result)
