"""A real browser drives a widget notebook in JupyterLab.

JupyterLab serves a temporary folder holding a copy (outputs cleared) of the widget notebook;
headless Chromium (through Playwright, using the system's /usr/bin/chromium) opens it, runs all
cells from the Run menu, changes a control and reads the panel's result text, which must match
what the same panel computes in this process. Notebooks 05 (U sweep panel) and 06
(gear-compensation panel) move a slider with the keyboard; 08 unticks a checkbox of the design
panel. One server each. A screenshot is kept in
``test-artifacts/``.

Without chromium or playwright the test is skipped — unless ``BALLBAR_REQUIRE_BROWSER=1``, then it
fails.
"""

from __future__ import annotations

import os
import re
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
from contextlib import contextmanager
from pathlib import Path

import nbformat
import pytest

import notebook_tools as nt

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]
ARTIFACTS = nt.REPO / "test-artifacts"

# Per widget notebook: the slider moved (its description) and how, its value after Run All (the
# compared cell after the panel sets it), the text the result must show for a slider value
# (computed by the same panel in this process), a pattern the result text must match, and how
# long Run All may take to reach the panel (06 runs joint sweeps and U sweeps first).


def _u_sweep_text(value: float) -> str:
    from ballbar_lab.widgets import USweepPanel

    return f"band {USweepPanel(applied_offset_deg=value).result.band_mm:.4f} mm"


def _gear_text(value: float) -> str:
    from ballbar_lab.widgets import GearCompensationPanel

    r = GearCompensationPanel(amplitude_mdeg=(12.0, 6.0), phase_deg=(value, 200.0)).result
    return f"lines raw {r.raw_optimum_deg:+.4f}°"


CASES = {
    "05_u_axis_sweep.ipynb": dict(slider="applied U offset (°)", key="ArrowLeft", presses=5, after_run_all=-0.25,
                                  expected_text=_u_sweep_text, pattern=r"LSC radius \d+\.\d{4} mm",
                                  timeout_ms=30_000),
    "06_gear_and_backlash.ipynb": dict(slider="72/rev phase (°)", key="ArrowLeft", presses=4, after_run_all=90.0,
                                       expected_text=_gear_text, pattern=r"compensated [+-]\d\.\d{4}°",
                                       timeout_ms=300_000),     # Run All reaches the panel after the sweeps (~1 min)
}


pytestmark = pytest.mark.browser


def _unavailable(reason: str):
    if os.environ.get("BALLBAR_REQUIRE_BROWSER") == "1":
        pytest.fail(f"BALLBAR_REQUIRE_BROWSER=1 but {reason}")
    pytest.skip(reason)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _get(url: str, method: str = "GET"):
    return urllib.request.urlopen(urllib.request.Request(url, method=method), timeout=2)


DESIGN_NOTEBOOK = "08_identification.ipynb"


def design_text(unticked) -> str:
    """The design panel's summary with the datums ``unticked`` (as the browser shows it)."""
    from ballbar_lab.widgets import DesignPanel

    panel = DesignPanel()
    for joint in unticked:
        panel.free[joint].value = False
    return panel.summary.value


DESIGN_AFTER_RUN_ALL = ("alpha",)      # the cell after the design panel unticks alpha
DESIGN_CLICK = "theta"                 # the browser then unticks theta


@pytest.fixture(params=sorted(CASES))
def lab(request, tmp_path):
    """A JupyterLab server on a free port, serving a cleared copy of one widget notebook; yields
    ``(url, notebook name)``."""
    NOTEBOOK = request.param
    jupyter = Path(sys.executable).with_name("jupyter")
    if not jupyter.exists():
        _unavailable(f"{jupyter} is missing (install the notebook extras)")
    root = tmp_path / "root"
    root.mkdir()
    nb = nt.read(nt.NOTEBOOKS / NOTEBOOK)
    for cell in nt.code_cells(nb):
        cell.outputs, cell.execution_count = [], None
    nbformat.write(nb, str(root / NOTEBOOK))
    port, token = _free_port(), secrets.token_hex(16)
    env = dict(os.environ)
    for var, sub in (("JUPYTER_CONFIG_DIR", "config"), ("JUPYTER_DATA_DIR", "data"),
                     ("JUPYTER_RUNTIME_DIR", "runtime"), ("JUPYTERLAB_SETTINGS_DIR", "settings"),
                     ("JUPYTERLAB_WORKSPACES_DIR", "workspaces")):
        env[var] = str(tmp_path / sub)  # keep the user's Jupyter set-up out of it
    # every cell in the DOM and rendered: with JupyterLab's default ("contentVisibility") a panel
    # scrolled out of view by Run All is not rendered, and its text cannot be read
    tracker = tmp_path / "settings" / "@jupyterlab" / "notebook-extension" / "tracker.jupyterlab-settings"
    tracker.parent.mkdir(parents=True)
    tracker.write_text('{"windowingMode": "none"}')
    cmd = [str(jupyter), "lab", "--no-browser", f"--port={port}", f"--ServerApp.token={token}",
           f"--ServerApp.root_dir={root}", "--LabApp.news_url=None",
           "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
           "--ServerApp.jpserver_extensions={'jupyter_lsp': False, 'jupyter_server_terminals': False}"]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        cmd.append("--allow-root")
    log = open(tmp_path / "server.log", "w")
    server = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, cwd=root)
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                _get(f"{base}/api/status?token={token}")
                break
            except OSError:
                if server.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("JupyterLab did not start:\n"
                                       + (tmp_path / "server.log").read_text()[-2000:])
                time.sleep(0.2)
        yield f"{base}/lab/tree/{NOTEBOOK}?token={token}", NOTEBOOK
    finally:
        try:
            _get(f"{base}/api/shutdown?token={token}", method="POST")
            server.wait(15)
        except (OSError, subprocess.TimeoutExpired):
            server.kill()  # only the server started above
            server.wait(5)
        log.close()


@contextmanager
def run_all_cells(url: str, notebook: str):
    """A headless Chromium page on ``url`` after Run All has been clicked; the screenshot of the
    page as it is at the end goes to ``test-artifacts/`` (also when the test fails)."""
    if not Path(CHROMIUM).exists():
        _unavailable(f"{CHROMIUM} is missing (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("playwright is not installed (pip install playwright)")
    ARTIFACTS.mkdir(exist_ok=True)
    shot = ARTIFACTS / f"browser_{Path(notebook).stem}.png"
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        try:
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.set_default_timeout(30_000)
            try:
                page.goto(url)
                page.locator(".jp-Notebook .jp-Cell").first.wait_for()
                page.locator(".jp-StatusBar-Widget", has_text="| Idle").first.wait_for()
                page.locator(".lm-MenuBar-item", has_text="Run").first.click()
                page.get_by_text("Run All Cells", exact=True).click()
                yield page
            finally:
                page.screenshot(path=str(shot))
        finally:
            browser.close()
    assert shot.stat().st_size > 10_000


def test_widget_notebook_in_jupyterlab(lab):
    url, notebook = lab
    case = CASES[notebook]
    with run_all_cells(url, notebook) as page:
        # the notebook's first panel result and the slider, once Run All has reached them
        result = page.locator(".ballbar-result").first
        slider = page.locator(".widget-slider", has_text=case["slider"]).first
        slider.wait_for(timeout=case["timeout_ms"])
        handle = slider.locator(".noUi-handle")
        page.wait_for_function(
            "([el, want]) => Math.abs(parseFloat(el.getAttribute('aria-valuetext')) - want) < 1e-9",
            arg=[handle.element_handle(), case["after_run_all"]], timeout=case["timeout_ms"])
        before = case["expected_text"](case["after_run_all"])
        page.wait_for_function("([el, s]) => el.innerText.includes(s)",
                               arg=[result.element_handle(), before], timeout=case["timeout_ms"])

        slider.scroll_into_view_if_needed()
        handle.focus()
        for _ in range(case["presses"]):
            handle.press(case["key"])
        new_value = float(handle.get_attribute("aria-valuetext"))  # aria-valuenow is rounded
        assert new_value != case["after_run_all"]
        after = case["expected_text"](new_value)
        # the kernel answers the slider once the cells queued by Run All are done
        page.wait_for_function("([el, s]) => el.innerText.includes(s)",
                               arg=[result.element_handle(), after], timeout=case["timeout_ms"])
        text = result.inner_text()
    assert after in text and before not in text
    assert re.search(case["pattern"], text)


def test_missing_browser_skips_or_fails_on_request(monkeypatch):
    monkeypatch.delenv("BALLBAR_REQUIRE_BROWSER", raising=False)
    with pytest.raises(pytest.skip.Exception, match="no chromium"):
        _unavailable("no chromium")
    monkeypatch.setenv("BALLBAR_REQUIRE_BROWSER", "1")
    with pytest.raises(pytest.fail.Exception, match="BALLBAR_REQUIRE_BROWSER=1 but no chromium"):
        _unavailable("no chromium")


@pytest.mark.parametrize("lab", [DESIGN_NOTEBOOK], indirect=True)
def test_design_panel_in_jupyterlab(lab):
    url, notebook = lab
    before = design_text(DESIGN_AFTER_RUN_ALL)
    after = design_text(DESIGN_AFTER_RUN_ALL + (DESIGN_CLICK,))
    assert before != after
    with run_all_cells(url, notebook) as page:
        result = page.locator(".ballbar-result").first
        result.wait_for(timeout=300_000)  # the cells before the panel run a few trammels
        page.wait_for_function("([el, s]) => el.innerText.includes(s)",
                               arg=[result.element_handle(), before], timeout=300_000)
        box = page.locator(".widget-checkbox", has_text=f"{DESIGN_CLICK} free").first
        checkbox = box.locator("input[type=checkbox]")
        assert checkbox.is_checked()
        checkbox.uncheck()
        page.wait_for_function("([el, s]) => el.innerText.includes(s)",
                               arg=[result.element_handle(), after])
        text = result.inner_text()
        alpha_checked = page.locator(".widget-checkbox", has_text="alpha free").first.locator(
            "input[type=checkbox]").is_checked()
    assert after in text and before not in text
    assert not alpha_checked and f"{DESIGN_CLICK} " not in text.split("predicted std:")[1]
    assert re.search(r"beta \d+\.\d{2} µdeg", text)
