"""Every command on bad input and interrupts: one error line ``ballbar-lab COMMAND: message``,
exit 2 (3 device, 130 Ctrl-C), no traceback; outputs get their folders and are never replaced
without --force; an interrupted simulate/acquire leaves the old pair, a complete new one or a
new one marked interrupted."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ballbar_lab.cli import main
from ballbar_lab.files.run import Run, load_run, save_run

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))


def err_of(capsys, command):
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert lines and lines[-1].startswith(f"ballbar-lab {command}: "), err
    return lines[-1]


@pytest.fixture
def source(tmp_path):
    t = np.arange(400) * 0.001
    run = Run.from_columns({"time_s": t, "reading_mm": 4.0 + t}, procedure="raw", simulated=True)
    save_run(run, tmp_path / "src")
    return tmp_path / "src.csv"


def test_simulate_makes_folders_and_refuses_to_overwrite(tmp_path, capsys):
    name = tmp_path / "new" / "deeper" / "c1"
    assert main(["simulate", str(name), "--samples", "400"]) == 0
    first = (tmp_path / "new" / "deeper" / "c1.csv").read_bytes()
    capsys.readouterr()
    assert main(["simulate", str(name), "--samples", "400", "--seed", "3"]) == 2
    assert "exists; pass --force" in err_of(capsys, "simulate")
    assert (tmp_path / "new" / "deeper" / "c1.csv").read_bytes() == first
    assert main(["simulate", str(name), "--samples", "400", "--seed", "3", "--force"]) == 0
    assert (tmp_path / "new" / "deeper" / "c1.csv").read_bytes() != first


@pytest.mark.parametrize("argv, message", [
    (["simulate", "{tmp}/c", "--seed", "-1"], "--seed: expected an integer ≥ 0"),
    (["simulate", "{tmp}/c", "--samples", "nan"], "--samples: expected an integer ≥ 2"),
    (["simulate", "{tmp}/c", "--radius-mm", "inf", "--samples", "10"], ""),
    (["simulate", "{tmp}/afile/c"], "is a file, not a folder"),
    (["simulate", "{tmp}/adir"], "is a directory"),
    (["analyse", "{tmp}/adir"], "is a directory"),
    (["analyse", "{tmp}/latin"], "not UTF-8"),
    (["analyse", "{tmp}/nested"], "nested too deeply"),
    (["analyse", "{tmp}/plan"], "'plan' must be an object"),
    (["analyse", "{tmp}/nothing.csv"], "does not exist"),
    (["demo", "--out", "{tmp}/afile"], "is a file, not a folder"),
    (["demo", "--out", "{tmp}/done"], "exists; pass --force"),
    (["demo", "--seed", "-1", "--out", "{tmp}/d2"], "--seed: expected an integer ≥ 0"),
    (["report", "--out", "{tmp}/afile"], "exists; pass --force"),
    (["report", "--out", "{tmp}/adir.csv"], "is a folder"),
    (["acquire", "--port", "{tmp}/tty", "--baud", "0", "--samples", "5", "--interval-s", "0.01",
      "-o", "{tmp}/g"], "baudrate must be a positive whole number"),
    (["acquire", "--port", "{tmp}/tty", "--samples", "5", "--interval-s", "0.01",
      "-o", "{tmp}/g"], "cannot open"),
    (["acquire", "--simulate", "{tmp}/src.csv", "--samples", "0", "--interval-s", "0.01",
      "-o", "{tmp}/g"], "--samples must be a whole number >= 1"),
    (["acquire", "--simulate", "{tmp}/src.csv", "--samples", "5", "--interval-s", "0.01",
      "-o", "{tmp}/src"], "exists; pass --force"),
    (["replay", "{tmp}/src.csv", "-o", "{tmp}/src", "--force"], "over its own input"),
    (["replay", "{tmp}/src.csv", "-o", "{tmp}/afile/x"], "is a file, not a folder"),
])
def test_bad_inputs_are_one_line_and_exit_2_or_3(tmp_path, source, capsys, argv, message):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir.csv").mkdir()
    (tmp_path / "adir.json").write_text('{"procedure": "raw"}')
    (tmp_path / "done").mkdir()
    (tmp_path / "done" / "summary.json").write_text("{}")
    for name, side in (("latin", '{"procedure": "circle", "note": "caf\xe9"}'.encode("latin-1")),
                       ("nested", ("[" * 50000 + "]" * 50000).encode()),
                       ("plan", json.dumps({"procedure": "circle", "nominal_radius_mm": 1.0,
                                            "plan": "fast"}).encode())):
        (tmp_path / f"{name}.csv").write_text("time_s,reading_mm\n0,1\n")
        (tmp_path / f"{name}.json").write_bytes(side)
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    try:
        code = main(args)
    except SystemExit as exc:  # a usage error found by the argument parser
        code = exc.code
    command = args[0]
    assert code == (3 if message == "cannot open" else 2)
    assert message in err_of(capsys, command)


def default_sigint():
    """In the child before exec: Ctrl-C back to its default. A shell without job control starts
    background jobs (``cmd &``, as CI may run the suite) with SIGINT ignored, and a Python started
    with SIGINT ignored keeps ignoring it, as it should."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def wait_for(path, child, timeout_s=60):
    deadline = time.monotonic() + timeout_s
    while not path.exists():
        assert child.poll() is None, child.communicate()[1].decode()
        assert time.monotonic() < deadline, f"{path} did not appear"
        time.sleep(0.005)


def test_ctrl_c_on_acquire_exits_130_with_an_interrupted_file(tmp_path, source):
    out = tmp_path / "sub" / "x"
    child = subprocess.Popen(
        [sys.executable, "-X", "faulthandler", "-m", "ballbar_lab.cli", "acquire", "--simulate", str(source),
         "--samples", "100000", "--interval-s", "0.001", "-o", str(out), "--progress", "none"],
        env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, preexec_fn=default_sigint)
    try:
        wait_for(tmp_path / "sub" / "x.csv", child)
        time.sleep(0.5)
        child.send_signal(signal.SIGINT)
        try:
            _, err = child.communicate(timeout=30)
        except subprocess.TimeoutExpired:  # say where it was: faulthandler dumps the stacks on SIGABRT
            child.send_signal(signal.SIGABRT)
            _, err = child.communicate(timeout=30)
            pytest.fail("no exit 30 s after Ctrl-C; the child's stacks:\n" + err.decode()[-4000:])
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    err = err.decode()
    assert child.returncode == 130 and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("ballbar-lab acquire: interrupted (Ctrl-C)")
    run = load_run(out)
    assert run.status == "interrupted" and run.meta["fault"]["kind"] == "interrupted"
    assert 0 < len(run) == run.meta["fault"]["samples_read"]
    assert f"holds {len(run)} samples" in err


# imports first (a Ctrl-C while Python itself starts is not the command's to handle)
SIMULATE = """
import sys
from ballbar_lab.cli import main
import ballbar_lab.virtual.simulate, ballbar_lab.files.run
sys.stdout.reconfigure(line_buffering=True)   # what the command printed is in the pipe at once
print("ready")
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("delay_s", [0.0, 0.3, 0.9, 1.8])
def test_ctrl_c_on_simulate_leaves_the_old_pair_or_a_complete_new_one(tmp_path, delay_s):
    name = tmp_path / "c"
    old = Run.from_columns({"time_s": [0.0, 1.0], "reading_mm": [1.0, 2.0]}, procedure="raw")
    save_run(old, name)
    child = subprocess.Popen(
        [sys.executable, "-c", SIMULATE, "simulate", str(name), "--samples", "200000",
         "--feedrate-mm-min", "100", "--force"], env=ENV, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, preexec_fn=default_sigint)
    assert child.stdout.readline() == b"ready\n"
    time.sleep(delay_s)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    err = err.decode()
    assert "Traceback" not in err
    # -SIGINT: the signal came after the command had finished, while Python shut down (it restores
    # the default handler then); the command's own output says it wrote the new pair
    finished = b"wrote " in out
    assert child.returncode in (0, 130) or (child.returncode == -signal.SIGINT and finished), err
    run = load_run(name)
    if child.returncode == 130:
        assert err.strip().splitlines()[-1] in ("ballbar-lab simulate: interrupted (Ctrl-C)",
                                                "ballbar-lab: interrupted (Ctrl-C)")
    assert run == old or (run.status == "complete" and len(run) > 2)
    if finished:
        assert run.status == "complete" and len(run) > 2
    assert not list(tmp_path.glob("*.tmp"))
