"""What importing the faces costs: the command line's parser and the widgets load no pandas or
scipy, and each subcommand loads what it needs only when it runs."""

import subprocess
import sys

import pytest

HEAVY = ("pandas", "scipy", "matplotlib", "ipywidgets")


def loaded_after(code: str) -> set:
    """The heavy modules in sys.modules after running ``code`` in a fresh interpreter."""
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sorted("
                          f"m for m in {HEAVY!r} if m in sys.modules)))"],
                         capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_the_command_line_parser_loads_neither_pandas_nor_scipy():
    assert loaded_after("import ballbar_lab.cli; ballbar_lab.cli.build_parser()") == set()


def test_help_text_still_lists_the_presets_and_procedures():
    out = subprocess.run([sys.executable, "-m", "ballbar_lab.cli", "acquire", "--help"],
                         capture_output=True, text=True, check=True).stdout
    assert "heidenhain_nd" in out and "circle" in out


@pytest.mark.parametrize("module", ["ballbar_lab.widgets", "ballbar_lab.acquire",
                                    "ballbar_lab.procedures", "ballbar_lab.analysis.fit"])
def test_importing_a_module_defers_the_heavy_libraries(module):
    assert loaded_after(f"import {module}") == set()


def test_the_deferred_names_still_resolve():
    code = ("import ballbar_lab.acquire as a, ballbar_lab.procedures as p, ballbar_lab.widgets as w\n"
            "assert callable(a.record) and 'heidenhain_nd' in a.PRESETS\n"
            "assert callable(p.virtual_source) and callable(w.sweep.circle_test)\n")
    assert "pandas" not in loaded_after(code)  # the run format no longer needs pandas


@pytest.fixture(scope="module")
def simulated_circle(tmp_path_factory):
    """A 3 600-sample simulated raw circle run on disk."""
    import numpy as np

    from ballbar_lab.files.run import save_run
    from ballbar_lab.virtual.simulate import VirtualRobot, default_base_ball_mm, simulate_circle
    run = simulate_circle(VirtualRobot(), default_base_ball_mm(), rng=np.random.default_rng(0),
                          n_samples=3600)
    csv_path, _ = save_run(run, tmp_path_factory.mktemp("analyse") / "c3600")
    return csv_path


def loaded_by_analyse(csv_path) -> set:
    """The heavy modules loaded by ``ballbar-lab analyse csv_path``, which must succeed."""
    code = ("import runpy, sys\n"
            f"sys.argv = ['ballbar-lab', 'analyse', {str(csv_path)!r}]\n"
            "try:\n    runpy.run_module('ballbar_lab.cli', run_name='__main__')\n"
            "except SystemExit as exc:\n    assert exc.code in (None, 0), exc.code\n")
    return loaded_after(code)


def test_analyse_of_a_simulated_run_loads_no_pandas(simulated_circle):
    assert "pandas" not in loaded_by_analyse(simulated_circle)


def test_analyse_of_a_simulated_run_loads_no_scipy(simulated_circle):
    assert "scipy" not in loaded_by_analyse(simulated_circle)


def test_analyse_of_an_imported_record_loads_no_pandas(tmp_path):
    from ballbar_lab.cli import main
    from ballbar_lab.files.examples import real_layouts_folder
    source = real_layouts_folder() / "tracker_circle_latin1.csv"
    assert main(["import", str(source), "-o", str(tmp_path / "t")]) == 0
    assert "pandas" not in loaded_by_analyse(tmp_path / "t.csv")
