"""Run file format: round trips, byte stability, validation errors, truncated recordings."""

import hashlib
import json

import numpy as np
import pandas as pd
import pytest

from ballbar_lab.errors import RunFileError
from ballbar_lab.files.run import (PROCEDURES, Run, csv_header, format_rows, load_run, run_paths,
                            save_run, validate_run)


def raw_run(rng, n=50, **meta):
    t = np.cumsum(rng.uniform(0.0009, 0.0011, n))
    cols = {"time_s": t, "reading_mm": rng.normal(5.0, 1.0, n),
            "q_deg.W": rng.normal(0, 30, n), "q_deg.U": rng.normal(0, 30, n),
            "temperature_c": rng.normal(20, 0.1, n)}
    meta = {"procedure": "raw", "simulated": True, **meta}
    return Run.from_columns(cols, **meta)


def test_round_trip_is_exact_and_bytes_are_stable(tmp_path):
    rng = np.random.default_rng(0)
    run = raw_run(rng, plan={"interval_s": 0.001, "n_samples": 50}, robot="fanuc_like")
    c1, j1 = save_run(run, tmp_path / "a")
    c2, j2 = save_run(run, tmp_path / "b.csv")
    assert c1.read_bytes() == c2.read_bytes() and j1.read_bytes() == j2.read_bytes()
    back = load_run(tmp_path / "a.json")
    assert back == run
    assert np.array_equal(back.table.to_numpy(), run.table.to_numpy())
    # saving the loaded run again reproduces the bytes
    c3, j3 = save_run(back, tmp_path / "c")
    assert c3.read_bytes() == c1.read_bytes() and j3.read_bytes() == j1.read_bytes()
    text = c1.read_bytes()
    assert b"\r" not in text and text.endswith(b"\n")
    assert text.splitlines()[0] == b"time_s,reading_mm,q_deg.W,q_deg.U,temperature_c"
    side = j1.read_text()
    stored = json.loads(side)
    record = stored.pop("data_file")
    assert side.endswith("}\n") and stored == run.meta
    assert record == {"rows": 50, "columns": run.columns,
                      "sha256": hashlib.sha256(c1.read_bytes()).hexdigest()}
    assert side == json.dumps(dict(run.meta, data_file=record), sort_keys=True, indent=2) + "\n"


def test_values_keep_twelve_significant_digits():
    run = Run.from_columns({"time_s": [0.0, 1 / 3], "reading_mm": [np.pi, -np.e]},
                           procedure="raw")
    assert run.reading_mm[0] == 3.14159265359
    assert abs(run.time_s[1] - 1 / 3) < 1e-12
    assert format_rows([[np.pi, 1e-7, 123456.0]]) == "3.14159265359,1e-07,123456\n"


def test_column_order_is_canonical():
    run = Run.from_columns({"extra": [1.0], "q_deg.U": [2.0], "radius_mm": [200.0],
                            "angle_deg": [0.0], "q_deg.W": [3.0]},
                           procedure="circle", nominal_radius_mm=200.0)
    assert run.columns == ["angle_deg", "radius_mm", "q_deg.U", "q_deg.W", "extra"]
    assert run.joint_names == ["U", "W"]
    assert run.q_deg.tolist() == [[2.0, 3.0]]


def test_synchronised_circle_with_only_two_columns_loads(tmp_path):
    (tmp_path / "c.csv").write_text("angle_deg,radius_mm\n0,200.001\n120,199.999\n240,200\n")
    (tmp_path / "c.json").write_text('{"procedure": "circle", "nominal_radius_mm": 200}')
    run = load_run(tmp_path / "c.csv")
    assert run.procedure == "circle" and not run.simulated and len(run) == 3
    assert run.radius_mm.tolist() == [200.001, 199.999, 200.0]
    assert run.time_s is None and run.reading_mm is None


def test_properties_repr_and_with_meta():
    run = raw_run(np.random.default_rng(1), n=7)
    assert run.procedure == "raw" and run.simulated and len(run) == 7
    assert isinstance(run.time_s, np.ndarray) and run.reading_mm.shape == (7,)
    assert repr(run).startswith("Run(raw, 7 samples, simulated")
    new = run.with_meta(status="fault", fault={"kind": "timeout", "message": "x",
                                               "samples_read": 7})
    assert new.status == "fault" and run.status == "complete"
    assert "fault" in repr(new)
    with pytest.raises(RunFileError, match="no column 'length_mm'"):
        run.column("length_mm")


def test_numpy_metadata_becomes_plain_json():
    run = Run.from_columns({"length_mm": [200.0]}, procedure="link_setting",
                           setting_mm=np.float64(200.017), n=np.int32(3), v=np.arange(2))
    assert run.meta == {"procedure": "link_setting", "setting_mm": 200.017, "n": 3, "v": [0, 1]}
    with pytest.raises(RunFileError, match="plain JSON"):
        Run.from_columns({"length_mm": [200.0]}, procedure="link_setting", bad=float("nan"))


def test_truncated_last_line_is_dropped(tmp_path):
    run = raw_run(np.random.default_rng(2), n=10, status="recording")
    csv_path, _ = save_run(run, tmp_path / "r")
    text = csv_path.read_text()
    csv_path.write_text(text + "0.0123,4.5")  # killed mid-row
    assert load_run(csv_path) == run
    csv_path.write_text(text[:-7])  # cut inside the last row's last number
    back = load_run(csv_path)
    assert len(back) == 9 and back.table.equals(run.table.iloc[:9])
    # a finished file: an incomplete last line is dropped, a complete one is kept
    done = run.with_meta(status="complete")
    save_run(done, tmp_path / "r", force=True)
    csv_path.write_text(text + "0.0123,4.5")
    assert len(load_run(csv_path)) == 10
    (tmp_path / "r.json").write_text(json.dumps(done.meta))  # typed by hand: no data_file
    csv_path.write_text(text[:-1])  # no final newline (typed by hand)
    assert load_run(csv_path) == done


def test_header_only_and_empty_csv(tmp_path):
    (tmp_path / "h.json").write_text('{"procedure": "raw", "status": "recording"}')
    (tmp_path / "h.csv").write_text("time_s,reading_mm\n")
    run = load_run(tmp_path / "h")
    assert len(run) == 0 and run.columns == ["time_s", "reading_mm"]
    (tmp_path / "h.csv").write_text("")
    with pytest.raises(RunFileError, match="empty"):
        load_run(tmp_path / "h")


def test_run_paths():
    assert [p.name for p in run_paths("d/x")] == ["x.csv", "x.json"]
    assert [p.name for p in run_paths("d/x.json")] == ["x.csv", "x.json"]
    assert [p.name for p in run_paths("x.v2")] == ["x.v2.csv", "x.v2.json"]


def write(tmp_path, csv_text, meta):
    (tmp_path / "r.csv").write_text(csv_text)
    if isinstance(meta, bytes):
        (tmp_path / "r.json").write_bytes(meta)
    else:
        (tmp_path / "r.json").write_text(meta if isinstance(meta, str) else json.dumps(meta))
    return tmp_path / "r"


RAW = "time_s,reading_mm\n0,1\n0.001,1.1\n0.002,1.2\n"


@pytest.mark.parametrize("csv_text, meta, message", [
    (RAW, {"procedure": "wobble"}, "unknown procedure 'wobble'"),
    (RAW, {"simulated": True}, "no 'procedure'"),
    (RAW, '{"procedure": "raw",', "not valid JSON"),
    (RAW, "[1, 2]", "JSON object"),
    (RAW, {"procedure": "circle"}, "needs 'nominal_radius_mm'"),
    (RAW, {"procedure": "circle", "nominal_radius_mm": -3}, "positive finite number"),
    ("angle_deg,length_mm\n0,1\n", {"procedure": "circle", "nominal_radius_mm": 200},
     "angle_deg \\+ radius_mm or time_s \\+ reading_mm"),
    ("time_s,length_mm\n0,1\n", {"procedure": "raw"}, "missing \\['reading_mm'\\]"),
    ("time_s,angle_deg\n0,1\n", {"procedure": "gamma_turn"}, "needs one of the columns"),
    ("time_s,reading_mm\n0,1\n0.1,abc\n", {"procedure": "raw"}, "'reading_mm' is not numeric"),
    ("time_s,reading_mm\n0,1\n0.1,nan\n", {"procedure": "raw"}, "data line 2 has no number"),
    ("time_s,reading_mm\n0,1\n0.1,\n", {"procedure": "raw"}, "data line 2 has no number"),
    ("time_s,reading_mm\n0,1\n0.1,inf\n", {"procedure": "raw"}, "NaN or inf at row 1"),
    ("time_s,reading_mm\n0,1\n0.2,1\n0.1,1\n", {"procedure": "raw"}, "time_s decreases at row 2"),
    ("time_s,reading_mm\n0,1\n0,1\n", {"procedure": "raw", "acquired": True},
     "does not increase at row 1"),
    ("time_s,reading_mm\n0,1\n0.1\n", {"procedure": "raw"}, "data line 2 has no number"),
    ("time_s,reading_mm\n0,1\n0.1,2,3\n", {"procedure": "raw"}, "not a valid CSV table"),
    ("time_s,time_s\n0,1\n", {"procedure": "raw"}, "duplicate column"),
    (RAW, {"procedure": "raw", "status": "done"}, "unknown status 'done'"),
    (RAW, {"procedure": "raw", "fault": "timeout"}, "'fault' must be an object or null"),
    (RAW, {"procedure": "raw", "simulated": "yes"}, "'simulated' must be true or false"),
    (RAW, {"procedure": "raw", "plan": "fast"}, "'plan' must be an object"),
    (RAW, {"procedure": "raw", "plan": {"n_samples": 2.5}}, "'plan.n_samples' must be a whole"),
    (RAW, {"procedure": "raw", "link": {"fixture_reading_mm": 6.0, "extensions_mm": "55"}},
     "'link.extensions_mm' must be a list of positive numbers"),
    (RAW, {"procedure": "raw", "link": {"extensions_mm": [55.0]}}, "needs 'fixture_reading_mm'"),
    (RAW, {"procedure": "raw", "path": {"centre_mm": [0, "x", 1]}}, "'path.centre_mm'"),
    (RAW, {"procedure": "raw", "status": "fault",
           "fault": {"kind": "timeout", "message": "", "samples_read": 7}},
     "fault record says 7 samples"),
    (RAW, {"procedure": "raw", "data_file": {"rows": 4}}, "describes 4 samples, the CSV holds 3"),
    (RAW, {"procedure": "raw", "data_file": {"rows": 3, "sha256": "0" * 64}}, "SHA-256"),
    (RAW, '{"procedure": "raw", "note": "caf\xe9"}'.encode("latin-1"), "not UTF-8"),
    (RAW, "[" * 100000 + "]" * 100000, "nested too deeply"),
])
def test_validation_errors(tmp_path, csv_text, meta, message):
    with pytest.raises(RunFileError, match=message):
        load_run(write(tmp_path, csv_text, meta))


def test_missing_files(tmp_path):
    with pytest.raises(RunFileError, match="sidecar .*does not exist"):
        load_run(tmp_path / "nothing")
    (tmp_path / "only.json").write_text('{"procedure": "raw"}')
    with pytest.raises(RunFileError, match="only.csv does not exist"):
        load_run(tmp_path / "only.json")


def test_non_decreasing_time_is_allowed_unless_acquired():
    table = pd.DataFrame({"time_s": [0.0, 0.0, 1.0], "reading_mm": [1.0, 1.0, 2.0]})
    validate_run(table, {"procedure": "raw"})
    with pytest.raises(RunFileError, match="does not increase"):
        validate_run(table, {"procedure": "raw", "acquired": True})


def test_run_constructor_rejects_bad_tables():
    with pytest.raises(RunFileError, match="not numeric"):
        Run(pd.DataFrame({"time_s": ["a"], "reading_mm": [1.0]}), {"procedure": "raw"})
    with pytest.raises(RunFileError, match="equal lengths"):
        Run.from_columns({"time_s": [0.0, 1.0], "reading_mm": [1.0]}, procedure="raw")
    with pytest.raises(RunFileError, match="comma"):
        Run.from_columns({"time_s": [0.0], "reading,mm": [1.0]}, procedure="raw")
    with pytest.raises(RunFileError, match="DataFrame"):
        Run([1, 2], {"procedure": "raw"})


def test_every_procedure_name_is_accepted():
    for proc in PROCEDURES:
        meta = {"procedure": proc, "nominal_radius_mm": 200.0}
        Run.from_columns({"time_s": [0.0], "reading_mm": [1.0], "length_mm": [200.0]}, **meta)


def test_header_and_rows_helpers_match_save(tmp_path):
    run = raw_run(np.random.default_rng(3), n=4)
    csv_path, _ = save_run(run, tmp_path / "x")
    expected = csv_header(run.columns) + format_rows(run.table.to_numpy())
    assert csv_path.read_text() == expected


def test_round12_is_bit_identical_to_the_per_value_format():
    from ballbar_lab.files.format import round12, round12_reference
    rng = np.random.default_rng(12)
    parts = [rng.normal(0, 1, 20000) * 10.0 ** rng.integers(-15, 35, 20000),
             np.round(rng.uniform(-1e4, 1e4, 20000), 6),      # short decimals
             (np.arange(-5000, 5000) + 0.5) * 1e-11,            # ties at the 12th digit
             np.array([0.0, -0.0, 1e-320, 5e-324, 1e300, -1e308, 9.9999999999995,
                       999999999999.5, 1e12, 1e11, 0.1, 1 / 3, np.pi]),
             np.nextafter(10.0 ** np.arange(-30, 30), 0),
             np.nextafter(10.0 ** np.arange(-30, 30), 1e99)]
    x = np.concatenate(parts)
    got, want = round12(x), round12_reference(x)
    column = np.c_[x, x][:, 1]  # a strided column, as the loader rounds it: in place
    assert round12(column, out=column) is column
    assert np.array_equal(column.view(np.int64), want.view(np.int64))
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    for value in (-90.0, 1 / 3, 1e-320, 999999999999.5, 0.0):  # constant columns (held joints)
        column = np.full(100, value)
        column[::3] = -column[::3] if value == 0 else value  # zeros of both signs
        assert np.array_equal(round12(column).view(np.int64),
                              round12_reference(column).view(np.int64))


def test_existing_pair_is_refused_without_force(tmp_path):
    run = raw_run(np.random.default_rng(4), n=5)
    save_run(run, tmp_path / "p")
    with pytest.raises(RunFileError, match="exists; pass force=True"):
        save_run(run, tmp_path / "p")
    other = raw_run(np.random.default_rng(5), n=7)
    save_run(other, tmp_path / "p", force=True)
    assert load_run(tmp_path / "p") == other
    (tmp_path / "d.csv").mkdir()
    with pytest.raises(RunFileError, match="is a directory"):
        save_run(run, tmp_path / "d", force=True)
    with pytest.raises(RunFileError, match="does not exist; create it"):
        save_run(run, tmp_path / "missing" / "x")
    (tmp_path / "d.json").write_text('{"procedure": "raw"}')
    with pytest.raises(RunFileError, match="is a directory"):
        load_run(tmp_path / "d")


def test_a_new_csv_under_the_old_sidecar_is_not_a_pair(tmp_path):
    """A kill between the two renames: new data, old sidecar. Same row count, other values."""
    old = raw_run(np.random.default_rng(6), n=20)
    new = raw_run(np.random.default_rng(7), n=20)
    save_run(old, tmp_path / "old")
    save_run(new, tmp_path / "new")
    (tmp_path / "new.csv").replace(tmp_path / "old.csv")
    with pytest.raises(RunFileError, match="SHA-256"):
        load_run(tmp_path / "old")
    assert not list(tmp_path.glob("*.tmp"))


def test_interrupted_save_leaves_the_old_pair(tmp_path, monkeypatch):
    import ballbar_lab.files.format as fmt
    old = raw_run(np.random.default_rng(8), n=30)
    save_run(old, tmp_path / "r")
    before = [(tmp_path / n).read_bytes() for n in ("r.csv", "r.json")]
    calls = {"n": 0}
    real = fmt.format_rows

    def interrupted(values):
        calls["n"] += 1
        raise KeyboardInterrupt
    monkeypatch.setattr(fmt, "format_rows", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_run(raw_run(np.random.default_rng(9), n=30), tmp_path / "r", force=True)
    monkeypatch.setattr(fmt, "format_rows", real)
    assert calls["n"] == 1
    assert [(tmp_path / n).read_bytes() for n in ("r.csv", "r.json")] == before
    assert not list(tmp_path.glob("*.tmp")) and load_run(tmp_path / "r") == old


def test_one_normalisation_per_run(monkeypatch):
    import ballbar_lab.files.run as run_module
    calls = {"n": 0}
    real = run_module._float_columns

    def counting(table):
        calls["n"] += 1
        return real(table)
    monkeypatch.setattr(run_module, "_float_columns", counting)
    Run.from_columns({"time_s": [0.0, 1.0], "reading_mm": [1.0, 2.0]}, procedure="raw")
    assert calls["n"] == 1


def test_columns_are_arrays_and_the_dataframe_is_built_on_demand():
    import pickle

    import ballbar_lab.files.checks as checks
    run = Run.from_columns({"time_s": [0.0, 0.1 + 0.2], "reading_mm": [1, 2]}, procedure="raw")
    assert run._table is None and run.columns == list(run.arrays)
    t = run.column("time_s")
    assert t.tolist() == [0.0, 0.3] and t is run.time_s and not t.flags.writeable
    with pytest.raises(ValueError):
        t[0] = 5.0  # a Run cannot be changed through its arrays
    with pytest.raises(AttributeError):
        run.meta = {}
    frame = run.table
    assert frame is run.table and list(frame.columns) == run.columns
    assert frame["reading_mm"].tolist() == [1.0, 2.0]
    # with_meta and a Run built from another Run's arrays neither copy nor round them again
    calls = {"n": 0}
    real = checks.round12

    def counting(values):
        calls["n"] += 1
        return real(values)
    checks.round12 = counting
    try:
        later = run.with_meta(status="fault", fault={"kind": "k", "message": "", "samples_read": 2})
        again = Run(dict(run.arrays, extra=[5.0, 6.0]), run.meta)
    finally:
        checks.round12 = real
    assert calls["n"] == 1  # the new column only
    assert later.time_s is run.time_s and again.reading_mm is run.reading_mm
    assert later.status == "fault" and again.column("extra").tolist() == [5.0, 6.0]
    back = pickle.loads(pickle.dumps(run))
    assert back == run and back is not run
    assert Run(run.table, run.meta) == run  # a DataFrame is still taken


def test_loading_and_saving_need_no_pandas(tmp_path):
    import subprocess
    import sys
    code = ("import sys\nfrom ballbar_lab.files.run import Run, load_run, save_run\n"
            "run = Run.from_columns({'time_s': [0.0, 1.0], 'reading_mm': [1.0, 2.0]}, "
            "procedure='raw')\n"
            f"save_run(run, {str(tmp_path / 'r')!r})\n"
            f"assert load_run({str(tmp_path / 'r.csv')!r}) == run\n"
            "print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
