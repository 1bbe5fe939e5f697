"""Helpers shared by the real-browser tests (``test_browser.py``: JupyterLab; ``test_voila.py``: the app view).

Chromium comes from Debian's package (found on PATH) and is driven by
Playwright through ``executable_path``; each test starts its own server on
127.0.0.1 with private Jupyter settings, and every request that is not for that
server is aborted (on a closed network it would hang) and recorded. Locally,
without chromium, the tests skip; under ``CI=true`` they must run. Set
``MRAC_SCREENSHOT_DIR`` to keep the screenshots and latency tables (the
README's come from there).

The page is the size of a 1280 x 720 screen (:data:`SCREEN`), where the explorer must fit: nothing cut
off at the right (:func:`assert_fits`), and the controls, the status line and both rows of panels within
:data:`EXPLORER_HEIGHT` pixels, seen together.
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
#: The reviewer's screen, and the most the explorer may take of its height (a browser's or JupyterLab's bars
#: take the rest of 720 pixels).
SCREEN, EXPLORER_HEIGHT = (1280, 720), 600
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


def screen_context(browser, zoom: float = 1.0):
    """A new context of ``browser`` the size of :data:`SCREEN` at ``zoom`` (1.25: a 1024 x 576 page at 1.25
    device pixels per CSS pixel, as a browser zoomed to 125 % on that screen)."""
    width, height = (round(side / zoom) for side in SCREEN)
    return browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=zoom)


@contextlib.contextmanager
def local_browser(base: str):
    """Headless Chromium with a :func:`screen_context` that reaches only ``base``; yields ``(context, outside)``
    (``context.browser`` makes more). ``outside`` records the requests aborted (:func:`local_only`): on a
    closed network they would hang.
    """
    from playwright import sync_api  # (imported by require_browser() before any test gets here)

    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        context = screen_context(browser)
        try:
            yield context, local_only(context, base)
        finally:
            context.close()
            browser.close()


#: What of the explorer the page cuts off or crowds: every control, readout and text ending past the
#: explorer's container (or overflowing its own box), the canvas wider than the container or painted at fewer
#: pixels than it shows (blurred), and the explorer's height.
LAYOUT = """app => {
    const box = app.parentElement.getBoundingClientRect(), cut = [];
    for (const el of app.querySelectorAll("button, input, select, .widget-label, .widget-readout, .noUi-target, "
                                          + ".widget-html-content")) {
        const b = el.getBoundingClientRect();
        if (b.width > 0 && (b.right > box.right + 0.5 || el.scrollWidth > el.clientWidth + 1)) {
            cut.push(`${el.className}: "${el.textContent.trim().slice(0, 40)}" ends at ${Math.round(b.right)}`);
        }
    }
    const canvas = app.querySelector(".mrac-figure canvas"), shown = canvas.getBoundingClientRect();
    return {cut, right: Math.round(box.right), canvas: [shown.width, shown.right, canvas.width],
            ratio: window.devicePixelRatio, height: Math.round(app.getBoundingClientRect().height),
            page: [document.scrollingElement.scrollWidth, window.innerWidth]};
}"""


def assert_fits(app, where: str, height: int | None = EXPLORER_HEIGHT):
    """Nothing of the explorer ``app`` cut off at the right, its canvas sharp, and (unless ``height`` is None)
    the explorer at most ``height`` pixels tall; ``where`` says the page, for the messages."""
    got = app.evaluate(LAYOUT)
    assert not got["cut"], f"{where}: cut off or crowded: {got['cut']}"
    width, right, backing = got["canvas"]
    assert right <= got["right"] + 0.5, f"{where}: the canvas ends at {right:.0f}, past its container ({got['right']})"
    assert abs(backing - width * got["ratio"]) <= 1, \
        f"{where}: the canvas shows {width:.0f} CSS pixels with {backing} at {got['ratio']} per pixel: blurred"
    assert got["page"][0] <= got["page"][1], f"{where}: the page scrolls sideways ({got['page']})"
    if height is not None:
        assert got["height"] <= height, f"{where}: the explorer is {got['height']} px tall; at most {height} px " \
                                        f"leave the controls and both rows of panels on one 720-px screen"


def click_at(page, locator):
    """A click on the middle of ``locator`` as a reader's, for :func:`timed_change`: the pointer is moved
    there now (the hover drawn), and the returned action presses and releases it there. Playwright's own
    ``click()`` also checks, in the page and inside the press's own events, that the press lands on the element
    (elementsFromPoint: some milliseconds that a reader's click does not take)."""
    locator.scroll_into_view_if_needed()
    box = locator.bounding_box()
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    assert locator.evaluate("(el, [x, y]) => el.contains(document.elementFromPoint(x, y))", [x, y]), \
        f"something covers {locator} at ({x:.0f}, {y:.0f})"
    page.mouse.move(x, y)
    page.wait_for_timeout(100)
    return lambda: page.mouse.click(x, y)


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
    would be; ``input`` for a dropdown's choice) and from just before the test's call (which adds
    Playwright's delivery of the press, some milliseconds to some tens). Clicks are :func:`click_at`'s.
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
    """Two key presses on each slider of ``sliders`` ((label, CSS class) pairs), then the ŝ_b flip to -1.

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

    top = figure.bounding_box()["y"]
    timed_change(page, figure, click_at(page, app.locator(".mrac-sign-b button", has_text="-1")), "ŝ_b flip to -1",
                 latencies)
    sync_api.expect(status).to_contain_text("diverged at t =", timeout=30_000)
    sync_api.expect(status).to_contain_text("implemented sign opposite to sgn b_p")
    assert abs(figure.bounding_box()["y"] - top) < 0.5, \
        "the longer status line of a stop should not move the panels (the status keeps the height of two lines)"
    page.wait_for_timeout(300)
    new_png = figure.screenshot()
    assert new_png != png, "the figure did not change after the ŝ_b flip"
    return new_png


def reset_and_other_commands(page, app, figure, status, latencies):
    """The reset button, a b_p typed into its box (off the grid, refused; on it, run), each other kind of
    command from the dropdown, and a step of the frequency slider (enabled for those kinds), after a short rest
    each: each change must change the figure, be timed into ``latencies`` and leave no internal error; the
    reset must bring back the lesson's example."""
    from playwright import sync_api

    page.wait_for_timeout(300)
    timed_change(page, figure, click_at(page, app.locator(".mrac-reset").first), "reset button", latencies)
    sync_api.expect(status).to_contain_text("3.254e-06", timeout=30_000)
    box = app.locator(".mrac-b-p-box input").first
    box.fill("0.75")
    box.press("Enter")
    sync_api.expect(status).to_contain_text("Invalid input: parameter 'b_p'", timeout=30_000)
    sync_api.expect(box).to_have_value("2", timeout=30_000)  # back to the run on display
    box.fill("3")
    timed_change(page, figure, lambda: box.press("Enter"), "b_p typed (3, Enter)", latencies)
    sync_api.expect(status).not_to_contain_text("Invalid input", timeout=30_000)
    assert "Internal error" not in status.inner_text()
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

