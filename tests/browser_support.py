"""Helpers shared by the real-browser tests (``test_browser.py``: JupyterLab; ``test_voila.py``: the app view).

Chromium comes from Debian's package (found on PATH) and is driven by
Playwright through ``executable_path``; each test starts its own server on
127.0.0.1 with private Jupyter settings, and every request that is not for that
server is aborted (on a closed network it would hang) and recorded. Locally,
without chromium, the tests skip; under ``CI=true`` they must run. Set
``MRAC_SCREENSHOT_DIR`` to keep the screenshots and latency tables (the
README's come from there).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import tempfile
import time
import urllib.request
from pathlib import Path

import pytest

from mrac_lesson.files import atomic_output
from mrac_lesson.flags import in_ci

NOTEBOOK_DIR = Path(__file__).resolve().parents[1] / "notebooks"
EXPLORER = next(iter(sorted(NOTEBOOK_DIR.glob("*explorer*.ipynb"))), None)
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
IN_CI = in_ci()
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def require_browser():
    """Playwright's sync API, once the explorer notebook and chromium are there (skip, or under CI raise)."""
    if EXPLORER is None:
        if IN_CI:
            raise RuntimeError(f"CI=true but no explorer notebook (*explorer*.ipynb) in {NOTEBOOK_DIR}")
        pytest.skip(f"no explorer notebook (*explorer*.ipynb) in {NOTEBOOK_DIR}", allow_module_level=True)
    if CHROMIUM is None:
        if IN_CI:
            raise RuntimeError("CI=true but no chromium on PATH: .ci/run must install Debian's chromium")
        pytest.skip("no chromium on PATH (apt-get install chromium); the browser test runs in CI",
                    allow_module_level=True)
    return pytest.importorskip("playwright.sync_api", reason="the playwright package is not installed")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def private_jupyter_env(root: Path) -> dict:
    """The environment of a server whose Jupyter configuration, runtime files and settings are all under ``root``."""
    return dict(os.environ, JUPYTER_CONFIG_DIR=str(root / "config"), JUPYTER_RUNTIME_DIR=str(root / "runtime"),
                JUPYTERLAB_SETTINGS_DIR=str(root / "settings"), JUPYTERLAB_WORKSPACES_DIR=str(root / "workspaces"))


def start_server(cmd, env, cwd, log_path: Path, ready_url: str, name: str, timeout: float = 90):
    """Start ``cmd`` and wait until ``ready_url`` answers 200; returns ``(process, log file)``."""
    log = open(log_path, "w")
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, cwd=cwd)
    deadline = time.monotonic() + timeout
    while True:
        try:
            with urllib.request.urlopen(ready_url, timeout=2) as reply:
                if reply.status == 200:
                    return proc, log
        except OSError:
            pass
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            log.close()
            raise RuntimeError(f"{name} did not start: {log_path.read_text()[-2000:]}")
        time.sleep(0.5)


def stop_server(proc, log):
    proc.terminate()
    try:
        proc.wait(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
    log.close()


def local_only(context, base: str) -> list:
    """Abort every request of ``context`` not for ``base``; returns the list the aborted URLs are recorded in."""
    outside = []

    def route(route):
        if route.request.url.startswith(base):
            route.continue_()
        else:
            outside.append(route.request.url)
            route.abort()

    context.route("**/*", route)
    return outside


@contextlib.contextmanager
def local_browser(base: str):
    """Headless Chromium with a 1500 x 1100 page context that reaches only ``base``; yields ``(context, outside)``.

    ``outside`` records the requests aborted (:func:`local_only`): on a closed network they would hang.
    """
    from playwright import sync_api  # (imported by require_browser() before any test gets here)

    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        context = browser.new_context(viewport={"width": 1500, "height": 1100})
        try:
            yield context, local_only(context, base)
        finally:
            context.close()
            browser.close()


def shoot(locator, name):
    image = locator.screenshot()
    folder = os.environ.get("MRAC_SCREENSHOT_DIR")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_bytes(image)
    return image


WATCH_FIGURE = """el => {
    window.__mracChanged = null;
    window.__mracInput = null;
    if (!window.__mracInputWatched) {  // the first press (or a dropdown's choice) after each arming, as the page saw it
        const seen = e => { if (window.__mracInput === null) { window.__mracInput = e.timeStamp; } };
        for (const kind of ["keydown", "pointerdown", "input"]) { document.addEventListener(kind, seen, true); }
        window.__mracInputWatched = true;
    }
    if (el.__mracObserver) { el.__mracObserver.disconnect(); }
    el.__mracObserver = new MutationObserver(() => { window.__mracChanged = performance.now(); });
    // the canvas counts each picture it has painted in its data-frame attribute (an <img> changes its src)
    el.__mracObserver.observe(el, {attributes: true, subtree: true, attributeFilter: ["src", "data-frame"]});
}"""


def timed_change(page, figure, act, what, latencies):
    """Do ``act`` (a key press or click) and measure, in the page, the time until the figure was painted anew.

    Two times are kept: from the page's ``keydown``/``pointerdown`` event (the press itself, as a reader's
    would be; ``input`` for a dropdown's choice) and from just before the test's call (which adds Playwright's delivery of the press: for a click,
    its checks that the button is visible and still, some tens of milliseconds).
    """
    figure.evaluate(WATCH_FIGURE)
    start = page.evaluate("() => performance.now()")
    act()
    try:
        page.wait_for_function("() => window.__mracChanged !== null", timeout=30_000)
    except Exception as exc:  # the page says why (a dead kernel, an error): keep its picture
        folder = Path(os.environ.get("MRAC_SCREENSHOT_DIR") or tempfile.mkdtemp(prefix="mrac-browser-"))
        folder.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(folder / "no_new_figure.png"), full_page=True)
        raise AssertionError(f"the figure did not change within 30 s of: {what}; the page is in "
                             f"{folder / 'no_new_figure.png'}") from exc
    changed, pressed = page.evaluate("() => [window.__mracChanged, window.__mracInput]")
    assert pressed is not None and start <= pressed <= changed, \
        f"{what}: the page should have seen the press before the new figure (press {pressed}, figure {changed})"
    latencies.append((what, changed - pressed, changed - start))


def move_sliders_and_flip_sign(page, app, figure, status, sliders, latencies):
    """Two key presses on each slider of ``sliders`` ((label, CSS class) pairs), then the s_b flip to -1.

    Each change must change the figure, be timed into ``latencies``, and leave no internal error; the flip
    must report the divergence and the wrong sign. Returns the figure's last screenshot.
    """
    from playwright import sync_api  # (imported by require_browser() before any test gets here)

    png = figure.screenshot()
    for what, selector in sliders:
        handle = app.locator(f"{selector} .noUi-handle").first
        handle.focus()
        for step in (1, 2):
            timed_change(page, figure, lambda: handle.press("ArrowLeft"), f"{what}, step {step}", latencies)
        page.wait_for_timeout(300)
        new_png = figure.screenshot()
        assert new_png != png, f"the figure did not change after moving the {what}"
        png = new_png
        assert "Internal error" not in status.inner_text()

    timed_change(page, figure, lambda: app.locator(".mrac-sign-b button", has_text="-1").click(), "s_b flip to -1",
                 latencies)
    sync_api.expect(status).to_contain_text("diverged at t =", timeout=30_000)
    sync_api.expect(status).to_contain_text("implemented sign opposite to sgn b_p")
    page.wait_for_timeout(300)
    new_png = figure.screenshot()
    assert new_png != png, "the figure did not change after the s_b flip"
    return new_png


def reset_and_other_commands(page, app, figure, status, latencies):
    """The reset button, each other kind of command from the dropdown, and a step of the frequency slider
    (enabled for those kinds), after a short rest each: each change must change the figure, be timed into
    ``latencies`` and leave no internal error; the reset must bring back the lesson's example."""
    from playwright import sync_api

    page.wait_for_timeout(300)
    timed_change(page, figure, lambda: app.locator(".mrac-reset").first.click(), "reset button", latencies)
    sync_api.expect(status).to_contain_text("3.254e-06", timeout=30_000)
    select = app.locator(".mrac-reference select").first
    kinds = [kind for kind in select.locator("option").all_inner_texts() if kind != "step"]
    assert kinds, "the command dropdown should offer kinds other than the step"
    for kind in kinds:
        page.wait_for_timeout(300)
        timed_change(page, figure, lambda: select.select_option(kind), f"command: {kind}", latencies)
        assert "Internal error" not in status.inner_text()
    page.wait_for_timeout(300)
    handle = app.locator(".mrac-ref-frequency .noUi-handle").first
    handle.focus()
    timed_change(page, figure, lambda: handle.press("ArrowLeft"), "frequency slider, step 1", latencies)
    assert "Internal error" not in status.inner_text()


def report_latencies(request, latencies, title: str, tsv_name: str):
    """Print (control, ms from the press, ms from the test's call) after the test and, with
    ``MRAC_SCREENSHOT_DIR``, write them as a TSV. Speed is reported, never asserted.
    """
    reporter = request.config.pluginmanager.getplugin("terminalreporter")
    capture = request.config.pluginmanager.getplugin("capturemanager")
    if latencies and reporter is not None:
        # past pytest's output capture (a fixture's teardown output is otherwise dropped when the test passed)
        with capture.global_and_fixture_disabled() if capture is not None else contextlib.nullcontext():
            reporter.write_line("")
            reporter.write_line(title)
            reporter.write_line(f"  {'':<28} {'from the press':>15} {'from the call':>14}")
            for what, pressed, called in latencies:
                reporter.write_line(f"  {what:<28} {pressed:12.0f} ms {called:11.0f} ms")
            reporter.write_line(f"  {'slowest':<28} {max(r[1] for r in latencies):12.0f} ms "
                                f"{max(r[2] for r in latencies):11.0f} ms")
    folder = os.environ.get("MRAC_SCREENSHOT_DIR")
    if folder and latencies:
        lines = [f"{what}\t{pressed:.0f}\t{called:.0f}" for what, pressed, called in latencies]
        Path(folder).mkdir(parents=True, exist_ok=True)
        with atomic_output(Path(folder) / tsv_name) as out:  # whole or not at all
            out.write("control\tms from the press\tms from the call\n" + "\n".join(lines) + "\n")

