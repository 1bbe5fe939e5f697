"""The explorer in a real browser: JupyterLab on 127.0.0.1, headless Chromium driven by Playwright.

Chromium comes from Debian's package (found on PATH) and is driven through
``executable_path``; every request that is not for the loopback server is
aborted. Locally, without chromium, the test skips; under ``CI=true`` it must
run. Set ``MRAC_SCREENSHOT_DIR`` to keep screenshots (the README's come from
here).
"""

from __future__ import annotations

import os
import secrets
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
EXPLORER = next(iter(sorted(NOTEBOOK_DIR.glob("*explorer*.ipynb"))), None)
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
IN_CI = os.environ.get("CI", "").lower() == "true"

if EXPLORER is None:
    if IN_CI:
        raise RuntimeError(f"CI=true but no explorer notebook (*explorer*.ipynb) in {NOTEBOOK_DIR}")
    pytest.skip(f"no explorer notebook (*explorer*.ipynb) in {NOTEBOOK_DIR}", allow_module_level=True)
if CHROMIUM is None:
    if IN_CI:
        raise RuntimeError("CI=true but no chromium on PATH: .ci/run must install Debian's chromium")
    pytest.skip("no chromium on PATH (apt-get install chromium); the browser test runs in CI", allow_module_level=True)

sync_api = pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def jupyterlab(tmp_path_factory):
    """A private JupyterLab serving a copy of the explorer notebook (autosave must not touch the repository)."""
    root = tmp_path_factory.mktemp("lab")
    work = root / "work"
    work.mkdir()
    shutil.copy(EXPLORER, work / EXPLORER.name)
    # no news pop-up over the notebook
    news = root / "settings" / "@jupyterlab" / "apputils-extension"
    news.mkdir(parents=True)
    (news / "notification.jupyterlab-settings").write_text('{"fetchNews": "false", "checkForUpdates": false}')
    port, token = free_port(), secrets.token_hex(16)
    env = dict(os.environ, JUPYTER_CONFIG_DIR=str(root / "config"), JUPYTER_RUNTIME_DIR=str(root / "runtime"),
               JUPYTERLAB_SETTINGS_DIR=str(root / "settings"), JUPYTERLAB_WORKSPACES_DIR=str(root / "workspaces"))
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
           f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
           f"--ServerApp.root_dir={work}", f"--LabApp.user_settings_dir={root / 'settings'}",
           f"--LabApp.workspaces_dir={root / 'workspaces'}", "--ServerApp.allow_root=True"]
    log = open(root / "jupyterlab.log", "w")
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=work)
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 90
    while True:
        try:
            with urllib.request.urlopen(f"{base}/api/status?token={token}", timeout=2) as reply:
                if reply.status == 200:
                    break
        except OSError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            raise RuntimeError(f"JupyterLab did not start: {(root / 'jupyterlab.log').read_text()[-2000:]}")
        time.sleep(0.5)
    yield dict(base=base, token=token, notebook=EXPLORER.name)
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()


@pytest.fixture(scope="module")
def page(jupyterlab):
    base = jupyterlab["base"]
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        context = browser.new_context(viewport={"width": 1500, "height": 1100})
        # Only the loopback server: an outside request would hang on this network, so abort it at once.
        context.route("**/*", lambda route: route.continue_() if route.request.url.startswith(base) else route.abort())
        pg = context.new_page()
        pg.set_default_timeout(60_000)
        pg.goto(f"{base}/lab/tree/{jupyterlab['notebook']}?token={jupyterlab['token']}")
        pg.wait_for_selector(".jp-Notebook", timeout=90_000)
        yield pg
        context.close()
        browser.close()


def shoot(locator, name):
    image = locator.screenshot()
    folder = os.environ.get("MRAC_SCREENSHOT_DIR")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_bytes(image)
    return image


def wait_for_new_figure(page, figure, old_src, old_png, what):
    page.wait_for_function("([el, old]) => el.src !== old", arg=[figure.element_handle(), old_src], timeout=30_000)
    page.wait_for_timeout(300)
    new_png = figure.screenshot()
    assert new_png != old_png, f"the figure did not change after {what}"
    return figure.get_attribute("src"), new_png


def run_all_cells(page):
    """Run -> Run All Cells, once the kernel is idle."""
    sync_api.expect(page.locator(".jp-StatusBar-Item", has_text="Idle").first).to_be_visible(timeout=90_000)
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()


WATCH_FIGURE = """el => {
    window.__mracChanged = null;
    if (el.__mracObserver) { el.__mracObserver.disconnect(); }
    el.__mracObserver = new MutationObserver(() => { window.__mracChanged = performance.now(); });
    el.__mracObserver.observe(el, {attributes: true, attributeFilter: ["src"]});
}"""


def timed_change(page, figure, act, what, latencies):
    """Do ``act`` (a key press or click) and measure, in the page, the time until the figure's image changed."""
    figure.evaluate(WATCH_FIGURE)
    start = page.evaluate("() => performance.now()")
    act()
    page.wait_for_function("() => window.__mracChanged !== null", timeout=30_000)
    latencies.append((what, page.evaluate("() => window.__mracChanged") - start))


@pytest.fixture(scope="module")
def latency_report(request):
    """Collects (control, milliseconds) and prints them after the test: speed is reported, not asserted."""
    latencies = []
    yield latencies
    reporter = request.config.pluginmanager.getplugin("terminalreporter")
    if latencies and reporter is not None:
        reporter.write_line("")
        reporter.write_line("explorer in the browser: key press (or click) to new figure")
        for what, ms in latencies:
            reporter.write_line(f"  {what:<28} {ms:7.0f} ms")
        worst = max(ms for _, ms in latencies)
        reporter.write_line(f"  {'slowest':<28} {worst:7.0f} ms")
    folder = os.environ.get("MRAC_SCREENSHOT_DIR")
    if folder and latencies:
        lines = [f"{what}\t{ms:.0f}" for what, ms in latencies]
        (Path(folder) / "explorer_latency.tsv").write_text("control\tms\n" + "\n".join(lines) + "\n")


def test_explorer_in_jupyterlab(page, tmp_path, latency_report):
    run_all_cells(page)
    app = page.locator(".mrac-explorer").first
    try:
        app.wait_for(state="visible", timeout=120_000)
    except sync_api.Error:
        page.screenshot(path=str(tmp_path / "page.png"), full_page=True)
        raise AssertionError(f"the explorer did not appear; page screenshot in {tmp_path / 'page.png'}")
    status = app.locator(".mrac-status")
    sync_api.expect(status).to_contain_text("final tracking error", timeout=60_000)
    sync_api.expect(status).to_contain_text("3.254e-06")
    figure = app.locator(".mrac-figure").first
    figure.scroll_into_view_if_needed()
    shoot(app, "explorer_lesson.png")
    # the frequency slider can do nothing to a step: it is disabled
    assert app.locator(".mrac-ref-frequency input, .mrac-ref-frequency .noUi-target[disabled], "
                       ".mrac-ref-frequency.mod-disabled, .mrac-ref-frequency [disabled]").count() > 0, \
        "the frequency slider should be disabled while the command is a step"
    png = figure.screenshot()

    sliders = [(f"Gamma slider {i}", f".mrac-gamma-{i}") for i in range(3)]
    sliders += [("Gamma scale", ".mrac-gamma-scale"), ("b_p slider", ".mrac-b-p"),
                ("amplitude slider", ".mrac-ref-amplitude"), ("t_final slider", ".mrac-t-final")]
    for what, selector in sliders:
        handle = app.locator(f"{selector} .noUi-handle").first
        handle.focus()
        for step in (1, 2):
            timed_change(page, figure, lambda: handle.press("ArrowLeft"), f"{what}, step {step}", latency_report)
        page.wait_for_timeout(300)
        new_png = figure.screenshot()
        assert new_png != png, f"the figure did not change after moving the {what}"
        png = new_png
        assert "Internal error" not in status.inner_text()

    timed_change(page, figure, lambda: app.locator(".mrac-sign-b button", has_text="-1").click(), "s_b flip to -1",
                 latency_report)
    sync_api.expect(status).to_contain_text("diverged at t =", timeout=30_000)
    sync_api.expect(status).to_contain_text("implemented sign opposite to sgn b_p")
    page.wait_for_timeout(300)
    assert figure.screenshot() != png, "the figure did not change after the s_b flip"
    shoot(app, "explorer_wrong_sign.png")
