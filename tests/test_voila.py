"""The explorer as an app page: Voila on 127.0.0.1, headless Chromium driven by Playwright, no internet.

``voila 08_explorer.ipynb`` (run in the notebooks folder, whose ``voila.json`` it
reads) shows the notebook's outputs, the sliders and the figures, and no code.
Voila's default page links two Font Awesome stylesheets on cdn.jsdelivr.net (and
through them its web fonts); on a closed network such a request hangs the page.
``notebooks/voila.json`` serves the page with a Content-Security-Policy that
allows only the local server, so the browser never sends those requests (the
widgets' own icon font is bundled and served locally; the explorer's painter is
sent by the kernel). It also drops the cells a page reader could not use: the
prediction cells and their runs, the checks and the exercises (by their tags),
so the page holds the text, the answers to open and the live explorer. The test serves a copy of
the notebook with that ``voila.json``, records and aborts every request that is
not for the local server, asserts that there was none, waits for the widgets,
checks that the explorer fits a 1280 x 720 screen (``browser_support.assert_fits``),
moves the Gamma, b_p and amplitude sliders, flips ŝ_b, resets, types a b_p, picks each other
command and steps the frequency, and checks each change in the figure, with the
latency reported (and, with ``MRAC_SCREENSHOT_DIR``, written
to ``app_latency.tsv`` beside the screenshot ``explorer_app.png``). A second page,
zoomed to 125 %, must cut nothing off either.
"""

from __future__ import annotations

import json
import shutil
import sys

import pytest

from browser_support import (EXPLORER, NOTEBOOK_DIR, assert_fits, free_port, local_browser, local_only,
                             move_sliders_and_flip_sign, private_jupyter_env, require_browser,
                             reset_and_other_commands, screen_context, shoot, start_server, stop_server)

sync_api = require_browser()

LATENCY_TITLE = "explorer as an app (Voila): key press (or click) to new figure"
LATENCY_TSV = "app_latency.tsv"
pytest.importorskip("voila", reason="voila is not installed (the suite extra installs it)")

VOILA_CONFIG = NOTEBOOK_DIR / "voila.json"

#: Collects the Content-Security-Policy refusals: what the page asked for and the browser did not fetch.
RECORD_CSP = """window.__mracRefused = [];
document.addEventListener("securitypolicyviolation", e => window.__mracRefused.push(e.blockedURI));"""


@pytest.fixture(scope="module")
def voila_app(tmp_path_factory):
    """A private Voila serving a copy of the explorer notebook with the suite's voila.json beside it."""
    assert VOILA_CONFIG.is_file(), f"{VOILA_CONFIG} is missing: the app view needs it to work offline"
    json.loads(VOILA_CONFIG.read_text())
    root = tmp_path_factory.mktemp("voila")
    work = root / "work"
    work.mkdir()
    shutil.copy(EXPLORER, work / EXPLORER.name)
    shutil.copy(VOILA_CONFIG, work / "voila.json")
    port = free_port()
    cmd = [sys.executable, "-m", "voila", "--no-browser", "--Voila.ip=127.0.0.1", f"--Voila.port={port}",
           "--Voila.port_retries=0", EXPLORER.name]
    base = f"http://127.0.0.1:{port}"
    proc, log = start_server(cmd, private_jupyter_env(root), work, root / "voila.log",
                             f"{base}/voila/static/voila.js", "Voila")
    yield dict(base=base, log=root / "voila.log")
    stop_server(proc, log)


@pytest.fixture(scope="module")
def app_page(voila_app):
    base = voila_app["base"]
    with local_browser(base) as (context, outside):  # outside requests recorded, then aborted
        context.add_init_script(RECORD_CSP)
        pg = context.new_page()
        sockets = []
        pg.on("websocket", lambda ws: sockets.append(ws.url))
        pg.set_default_timeout(60_000)
        pg.goto(f"{base}/", timeout=180_000)
        yield dict(page=pg, outside=outside, sockets=sockets)


def test_explorer_as_an_app_page_offline(app_page, voila_app, tmp_path, latency_report):
    page = app_page["page"]
    app = page.locator(".mrac-explorer").first
    try:
        app.wait_for(state="visible", timeout=180_000)
    except sync_api.Error:
        page.screenshot(path=str(tmp_path / "page.png"), full_page=True)
        raise AssertionError(f"the explorer's widgets never rendered; page screenshot in {tmp_path / 'page.png'}; "
                             f"Voila's log: {voila_app['log'].read_text()[-1500:]}")
    status = app.locator(".mrac-status")
    sync_api.expect(status).to_contain_text("final tracking error", timeout=60_000)
    sync_api.expect(status).to_contain_text("3.254e-06")

    # an app page: the outputs and the widgets, no code
    assert page.locator(".jp-InputArea-editor, .jp-InputArea .cm-editor").count() == 0, "the page shows code cells"
    assert "ml.explorer.Explorer()" not in page.content(), "the notebook's code should not be in the page"
    assert "Prediction first" not in page.content(), \
        "the prediction cells and their runs are the notebook's: voila.json should leave them out of the page"
    sync_api.expect(page.locator("summary", has_text="What the run shows").first).to_be_attached()

    figure = app.locator(".mrac-figure").first
    # the view a student scrolls to: the heading "Your explorer", its line of text, the explorer
    heading = page.locator("h2", has_text="Your explorer")
    (heading.first if heading.count() else app).evaluate("el => el.scrollIntoView({block: 'start'})")
    page.wait_for_timeout(300)
    assert_fits(app, "the app page at 1280 x 720")
    shoot(page, "explorer_app.png")  # the viewport: the app view as a student sees it

    controls = [("Gamma x1 slider", ".mrac-gamma-0"), ("Gamma scale", ".mrac-gamma-scale"),
                ("b_p slider", ".mrac-b-p"), ("amplitude slider", ".mrac-ref-amplitude")]
    move_sliders_and_flip_sign(page, app, figure, status, controls, latency_report)
    reset_and_other_commands(page, app, figure, status, latency_report)

    refused = page.evaluate("() => window.__mracRefused")
    print(f"\nrefused by the page's Content-Security-Policy (never requested): {refused}")
    outside_sockets = [url for url in app_page["sockets"] if not url.startswith(voila_app["base"].replace("http", "ws"))]
    assert app_page["outside"] == [], f"the app page asked hosts other than the local server: {app_page['outside']}"
    assert outside_sockets == [], f"the app page opened websockets elsewhere: {outside_sockets}"


def test_the_app_page_cuts_nothing_off_at_125_percent(app_page, voila_app):
    context = screen_context(app_page["page"].context.browser, zoom=1.25)
    local_only(context, voila_app["base"])
    try:
        page = context.new_page()
        page.set_default_timeout(60_000)
        page.goto(f"{voila_app['base']}/", timeout=180_000)
        app = page.locator(".mrac-explorer").first
        app.wait_for(state="visible", timeout=180_000)
        sync_api.expect(app.locator(".mrac-status")).to_contain_text("final tracking error", timeout=60_000)
        app.scroll_into_view_if_needed()
        page.wait_for_timeout(500)
        assert_fits(app, "the app page at 1280 x 720 zoomed to 125 %", height=None)  # (576 CSS pixels high)
    finally:
        context.close()
