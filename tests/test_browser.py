"""The explorer in a real browser: JupyterLab on 127.0.0.1, headless Chromium driven by Playwright.

The explorer's figure is a canvas the page paints from the data the kernel sends; a
change counts as shown when the canvas has painted the new picture (its
``data-frame`` attribute counts them). Chromium comes from Debian's package (found on PATH) and is driven through
``executable_path``; every request that is not for the loopback server is
aborted. Locally, without chromium, the test skips; under ``CI=true`` it must
run. Set ``MRAC_SCREENSHOT_DIR`` to keep screenshots (the README's come from
here). The page is a 1280 x 720 screen with JupyterLab's file browser open, where the explorer must fit
(``browser_support.assert_fits``). The helpers it shares with the app-view test (``test_voila.py``) are in
``browser_support.py``.
"""

from __future__ import annotations

import secrets
import shutil
import sys

import pytest

from browser_support import (EXPLORER, assert_fits, free_port, local_browser, move_sliders_and_flip_sign,
                             private_jupyter_env, require_browser, reset_and_other_commands, shoot, start_server,
                             stop_server)

sync_api = require_browser()

LATENCY_TITLE = "explorer in the browser: key press (or click) to new figure"
LATENCY_TSV = "explorer_latency.tsv"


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
    env = private_jupyter_env(root)
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", "--ServerApp.ip=127.0.0.1",
           f"--ServerApp.port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
           f"--ServerApp.root_dir={work}", f"--LabApp.user_settings_dir={root / 'settings'}",
           f"--LabApp.workspaces_dir={root / 'workspaces'}", "--ServerApp.allow_root=True"]
    base = f"http://127.0.0.1:{port}"
    proc, log = start_server(cmd, env, work, root / "jupyterlab.log", f"{base}/api/status?token={token}",
                             "JupyterLab")
    yield dict(base=base, token=token, notebook=EXPLORER.name)
    stop_server(proc, log)


@pytest.fixture(scope="module")
def page(jupyterlab):
    base = jupyterlab["base"]
    with local_browser(base) as (context, _outside):  # only the loopback server
        pg = context.new_page()
        pg.set_default_timeout(60_000)
        pg.goto(f"{base}/lab/tree/{jupyterlab['notebook']}?token={jupyterlab['token']}")
        pg.wait_for_selector(".jp-Notebook", timeout=90_000)
        yield pg


def run_all_cells(page):
    """Run -> Run All Cells, once the kernel is idle."""
    sync_api.expect(page.locator(".jp-StatusBar-Item", has_text="Idle").first).to_be_visible(timeout=90_000)
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()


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
    if not page.locator(".jp-FileBrowser").first.is_visible():  # the reviewer's JupyterLab: the file browser open
        page.locator(".jp-SideBar.jp-mod-left .lm-TabBar-tab[data-id='filebrowser']").first.click()
    sync_api.expect(page.locator(".jp-FileBrowser").first).to_be_visible()
    page.wait_for_timeout(500)  # the figure repaints to its narrower container
    assert_fits(app, "JupyterLab at 1280 x 720, file browser open")
    shoot(app, "explorer_lesson.png")
    # the frequency slider can do nothing to a step: it is disabled
    assert app.locator(".mrac-ref-frequency input, .mrac-ref-frequency .noUi-target[disabled], "
                       ".mrac-ref-frequency.mod-disabled, .mrac-ref-frequency [disabled]").count() > 0, \
        "the frequency slider should be disabled while the command is a step"

    sliders = [(f"Gamma slider {i}", f".mrac-gamma-{i}") for i in range(3)]
    sliders += [("Gamma scale", ".mrac-gamma-scale"), ("b_p slider", ".mrac-b-p"),
                ("amplitude slider", ".mrac-ref-amplitude"), ("t_final slider", ".mrac-t-final")]
    move_sliders_and_flip_sign(page, app, figure, status, sliders, latency_report)
    shoot(app, "explorer_wrong_sign.png")
    reset_and_other_commands(page, app, figure, status, latency_report)
