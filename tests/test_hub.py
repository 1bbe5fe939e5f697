"""A class on one JupyterHub: the README's admin block run as written, eight students in real browsers.

The admin's instructions are the fenced block between ``<!-- hub-admin:begin -->`` and ``<!-- hub-admin:end
-->`` in README.md. The test reads it and runs it, as root, in bash (``-eux -o pipefail``), with the values it
names at its top set to the test's: ``WHEEL`` (the wheel, built by ``pip wheel --no-deps`` from a copy of
the source tree, :func:`install_support.source_and_wheel`), ``PREFIX`` (a fresh folder under the temporary
directory), ``PYTHON`` (a Python >= 3.10 with ``venv`` that the students' accounts can run: the test's own
interpreter may sit under ``/root``), ``PORT`` (three free consecutive ports on 127.0.0.1) and ``CLASS`` (a
Unix group the test creates). Nothing else is changed: the block makes the venv, installs the wheel with
its ``suite`` extra and jupyterhub from the package index, configurable-http-proxy from npm, runs
``mrac-lesson warm-cache`` and ``mrac-lesson hub-config``, and starts JupyterHub, whose default
authenticator (PAM) and local spawner serve system accounts. Root owns the install: no student can write
the package or the shared cache of compiled kernels (checked).

Then ``N_STUDENTS`` accounts (``useradd``, random passwords by ``chpasswd``) each log in through the hub's
login page in a Chromium context of their own (Playwright, headless, every request off the hub aborted);
each opens a JupyterLab terminal and types ``mrac-lesson notebooks ~/mrac-lesson`` (the copy is made by
that student's own server, as that student); then one student opens ``mrac-lesson/08_explorer.ipynb`` and
runs it alone, then all the others at once (the rush); then each one moves the Gamma-scale slider twice and
flips the sign, all at the same time, each change checked to reach that student's figure (the canvas paints a new picture) and the flip to
report the divergence. Checked: every student's kernels were loaded from the shared cache (their cache
folder is the copy of the admin's, its indexes unchanged: nothing was compiled, and no cell said
"compiling"); as student A, reading, listing or writing student B's copy and cache is refused, for every
A and the next B.

Reported, never asserted (the terminal, after the test): each student's kernel memory (RSS and USS of the
ipykernel process), the time to the first figure after the kernel started and after Run All, the latency
of each slider step and of the flip with all students changing at once, and the machine's CPU during the
rush. Every wait is bounded; users, processes, ports and files are removed by finalizers, also when the
test fails. Needs root, useradd, setpriv, node and npm, chromium, playwright and psutil, and the package
index: skipped without them, except under ``CI`` where that is a failure.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from install_support import IN_CI, fail_or_skip, rmtree, say, source_and_wheel
from hub_support import (README, Accounts, CpuSampler, FIRST_FIGURE, admin_block, as_user, block_with_values,
                         end_process_group, free_ports, kernels_of, login, run_all_cells, screenshot_on_failure,
                         sha256, student_python, terminal_text, type_in_new_terminal, wait_for_lab, wait_for_url)

WHAT = "hub test"
N_STUDENTS = 8
#: Bounds (seconds): the admin's block up to a hub that answers; one student's login to a loaded JupyterLab;
#: any one browser wait; the whole test once the hub is up.
INSTALL_LIMIT, LOGIN_LIMIT, WAIT_LIMIT, TEST_LIMIT = 2400, 600, 300, 2400
#: The copy command a student types in a terminal (the README's).
COPY_COMMAND = "mrac-lesson notebooks ~/mrac-lesson"
EXPLORER = "mrac-lesson/08_explorer.ipynb"


def _requirements():
    """``(setpriv, npm, playwright's sync API)``, or skip (fail under CI) saying what is missing."""
    if os.name != "posix" or not hasattr(os, "geteuid"):
        pytest.skip("POSIX only (system accounts, file permissions)")
    if os.geteuid() != 0:
        fail_or_skip("needs root: it creates system accounts and runs JupyterHub's local spawner", WHAT)
    missing = [tool for tool in ("useradd", "userdel", "groupadd", "groupdel", "chpasswd", "setpriv", "node", "npm",
                                 "bash") if shutil.which(tool) is None]
    if missing:
        fail_or_skip(f"missing on PATH: {', '.join(missing)}", WHAT)
    try:
        import psutil  # noqa: F401
    except ImportError:
        fail_or_skip("the psutil package is not installed", WHAT)
    from browser_support import CHROMIUM

    if CHROMIUM is None:
        fail_or_skip("no chromium on PATH (apt-get install chromium)", WHAT)
    try:
        from playwright import sync_api
    except ImportError:
        fail_or_skip("the playwright package is not installed", WHAT)
    return shutil.which("setpriv"), shutil.which("npm"), sync_api


@pytest.fixture(scope="module")
def accounts(request):
    """The class: a group and ``N_STUDENTS`` system accounts, removed (with their processes) at the end."""
    setpriv, npm, sync_api = _requirements()
    made = Accounts(N_STUDENTS)
    try:
        students = made.create()
    except Exception as exc:  # noqa: BLE001 - a machine that cannot make accounts
        problems = made.remove()
        fail_or_skip(f"cannot create the students' accounts: {exc} {problems or ''}", WHAT)
    say(request.config, WHAT, f"created the group {made.group} and {len(students)} accounts "
                              f"({students[0].name} .. {students[-1].name})")
    try:
        yield dict(accounts=made, students=students, setpriv=setpriv, npm=npm, sync_api=sync_api)
    finally:
        problems = made.remove()
        say(request.config, WHAT, "removed the accounts" + (f"; problems: {problems}" if problems else ""))
        assert not problems, problems


@pytest.fixture(scope="module")
def hub(request, accounts):
    """The README's admin block, run as written with the test's values, up to a hub that answers."""
    students, setpriv = accounts["students"], accounts["setpriv"]
    python = student_python(setpriv, students[0])
    if python is None:
        fail_or_skip("no Python >= 3.10 with venv and ensurepip that an unprivileged account can run "
                     "(the test's own interpreter may be under /root)", WHAT)
    _src, wheel = source_and_wheel(request.config, WHAT)
    block = admin_block(README.read_text(encoding="utf-8"))
    base = Path(tempfile.mkdtemp(prefix="mrac-hub-", dir="/tmp" if os.path.isdir("/tmp") else None))
    os.chmod(base, 0o755)
    wheel_copy = base / wheel.name  # readable by everyone, as an admin's download would be
    shutil.copy2(wheel, wheel_copy)
    os.chmod(wheel_copy, 0o644)
    prefix = base / "mrac-lesson"
    port = free_ports(3)
    script = block_with_values(block, dict(WHEEL=wheel_copy, PREFIX=prefix, PYTHON=python, PORT=port,
                                           CLASS=accounts["accounts"].group))
    (base / "admin.sh").write_text(script)
    keep = {name: value for name, value in os.environ.items()
            if not name.startswith(("PYTHON", "VIRTUAL_ENV", "NUMBA_", "MRAC_", "JUPYTER", "PYTEST", "CONDA"))}
    node_dir = os.path.dirname(shutil.which("node"))
    env = dict(keep, PATH=os.pathsep.join(dict.fromkeys([node_dir, "/usr/local/bin", "/usr/bin", "/bin"])),
               LC_ALL="C.UTF-8")
    log_path = base / "admin.log"
    log = open(log_path, "w")
    say(request.config, WHAT, f"running the README's admin block (install, warm-cache, hub-config, jupyterhub) "
                              f"with PREFIX={prefix}, PYTHON={python}, PORT={port} ...")
    start = time.monotonic()
    proc = subprocess.Popen(["bash", "-eux", "-o", "pipefail", str(base / "admin.sh")], stdout=log,
                            stderr=subprocess.STDOUT, cwd=base, env=env, start_new_session=True, umask=0o022)
    try:
        url = f"http://127.0.0.1:{port}"
        seen = 0
        deadline = start + INSTALL_LIMIT
        up = False
        while time.monotonic() < deadline and proc.poll() is None:
            text = log_path.read_text(errors="replace")
            complete = text[seen:text.rfind("\n") + 1] if text.rfind("\n") >= seen else ""  # whole lines only
            for line in complete.splitlines():
                if line.startswith(("+ ", "mrac-lesson warm-cache:")) or line.startswith("  ["):
                    say(request.config, WHAT, line[:160])
            seen += len(complete)
            if "JupyterHub is now running" in text and wait_for_url(f"{url}/hub/health", time.monotonic() + 5):
                up = True
                break
            time.sleep(1)
        if not up:
            raise AssertionError(f"the admin block did not bring up a hub within {INSTALL_LIMIT} s (exit status "
                                 f"{proc.poll()}):\n{log_path.read_text(errors='replace')[-6000:]}")
        say(request.config, WHAT, f"the hub answers at {url} after {time.monotonic() - start:.0f} s")
        yield dict(url=url, prefix=prefix, base=base, log=log_path, admin_seconds=time.monotonic() - start,
                   python=python)
    finally:
        end_process_group(proc)
        log.close()
        for student in students:  # a server the hub did not stop
            from hub_support import end_processes_of

            end_processes_of(student.uid)
        if os.environ.get("MRAC_HUB_KEEP"):
            say(request.config, WHAT, f"kept {base} (MRAC_HUB_KEEP)")
        else:
            rmtree(base)


def _site_packages(prefix: Path) -> Path:
    found = sorted(prefix.glob("lib/python3*/site-packages"))
    assert len(found) == 1, f"one site-packages in the hub's venv, got {found}"
    return found[0]


def test_the_shared_install_is_read_only_for_students(hub, accounts):
    """The package, its notebooks and the shared cache of kernels: owned by root, read by all, written by none."""
    students, setpriv = accounts["students"], accounts["setpriv"]
    pkg = _site_packages(hub["prefix"]) / "mrac_lesson"
    shared = hub["prefix"] / "share" / "mrac_lesson" / "numba-cache"
    caches = sorted(shared.glob("mrac_lesson-*"))
    assert len(caches) == 1 and (caches[0] / ".mrac-lesson-warm.json").is_file(), \
        f"warm-cache should leave one keyed folder with its manifest in {shared}: {caches}"
    manifest = json.loads((caches[0] / ".mrac-lesson-warm.json").read_text())
    assert len(manifest["files"]) >= 20, f"the shared cache should hold every kernel's files, got {manifest['files']}"
    for path in [pkg, *pkg.rglob("*"), shared, *shared.rglob("*")]:
        st = path.lstat()
        assert st.st_uid == 0 and not st.st_mode & 0o022, f"{path} should be root's and writable by no one else"
    student = students[0]
    for target in (pkg / "intruder.py", pkg / "_notebooks" / "08_explorer.ipynb", caches[0] / "intruder.nbi"):
        proc = as_user(setpriv, student, ["sh", "-c", f"echo x >> '{target}'"])
        assert proc.returncode != 0 and "Permission denied" in proc.stderr, \
            f"{student.name} should not be able to write {target}: {proc.stderr}"
    proc = as_user(setpriv, student, [str(hub["prefix"] / "bin" / "mrac-lesson"), "warm-cache", "--list"])
    assert proc.returncode == 0 and "lesson" in proc.stdout, proc.stderr


def test_a_class_on_one_hub(hub, accounts, request, tmp_path):
    sync_api, setpriv, students = accounts["sync_api"], accounts["setpriv"], accounts["students"]
    from browser_support import CHROMIUM, CHROMIUM_ARGS, WATCH_FIGURE, local_only

    url = hub["url"]
    test_deadline = time.monotonic() + TEST_LIMIT
    shared = next((hub["prefix"] / "share" / "mrac_lesson" / "numba-cache").glob("mrac_lesson-*"))
    manifest = json.loads((shared / ".mrac-lesson-warm.json").read_text())
    report = {"students": students, "latency": [], "cpu": None}
    request.node.hub_report = report

    def remaining_ms():
        left = test_deadline - time.monotonic()
        assert left > 0, f"the hub test ran past its {TEST_LIMIT} s bound"
        return min(WAIT_LIMIT, left) * 1000

    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
        pages, outside = [], []
        try:
            for student in students:
                context = browser.new_context(viewport={"width": 1500, "height": 1100})
                outside.append(local_only(context, url))
                context.add_init_script(FIRST_FIGURE)
                page = context.new_page()
                page.set_default_timeout(WAIT_LIMIT * 1000)
                pages.append(page)

            # 1. every student logs in (the hub spawns their servers), and types the copy command in a terminal
            say(request.config, WHAT, f"{len(students)} students log in through the hub's login page ...")
            started = time.monotonic()
            for page, student in zip(pages, students):
                login(page, url, student)
            for page, student in zip(pages, students):
                _step(page, tmp_path, student, "login",
                      lambda: wait_for_lab(page, student, min(LOGIN_LIMIT * 1000, remaining_ms())))
            say(request.config, WHAT, f"all logged in, each in their JupyterLab, after {time.monotonic() - started:.0f} s")
            for page, student in zip(pages, students):
                _step(page, tmp_path, student, "terminal",
                      lambda: type_in_new_terminal(page, COPY_COMMAND, remaining_ms()))
            for page, student in zip(pages, students):
                copy = student.home / "mrac-lesson"
                _wait(lambda: (copy / ".mrac-lesson-copy.json").is_file(), remaining_ms() / 1000,
                      f"{student.name}'s terminal should have copied the suite into {copy}",
                      page, tmp_path, student)
                st = copy.stat()
                assert st.st_uid == student.uid and stat.S_IMODE(st.st_mode) == 0o700, \
                    f"{copy} should be {student.name}'s own, mode 0700; got uid {st.st_uid}, {oct(st.st_mode)}"
                assert (copy / "08_explorer.ipynb").stat().st_uid == student.uid
                student.timings["terminal"] = terminal_text(page)
            say(request.config, WHAT, f"every student copied the suite from a terminal ({COPY_COMMAND})")

            # 2. one student opens the explorer and runs it while the others wait (the first figure of a kernel
            # on a quiet hub); then the rush: all the others at once
            def open_explorers(group):
                for page, student in group:
                    student.timings["opened"] = time.time()
                    page.goto(f"{url}/user/{student.name}/lab/tree/{EXPLORER}", wait_until="commit")
                for page, student in group:
                    student.timings["run_all"] = _step(page, tmp_path, student, "run-all",
                                                       lambda: run_all_cells(page, remaining_ms()))
                for page, student in group:
                    app = page.locator(".mrac-explorer").first
                    _step(page, tmp_path, student, "explorer", lambda: (
                        app.wait_for(state="visible", timeout=remaining_ms()),
                        sync_api.expect(app.locator(".mrac-status")).to_contain_text("3.254e-06",
                                                                                    timeout=remaining_ms())))
                    first = page.evaluate("() => window.__mracFirstFigure")
                    assert first is not None, f"{student.name}: the explorer's figure should have been painted"
                    kernels = [k for k in kernels_of(student.uid) if k.create_time() >= student.timings["opened"] - 1]
                    assert kernels, f"{student.name}: no ipykernel process of theirs started for the explorer"
                    student.timings.update(first_figure=first / 1000, kernel_start=kernels[0].create_time(),
                                           kernel_pid=kernels[0].pid)

            group = list(zip(pages, students))
            say(request.config, WHAT, f"{students[0].name} opens {EXPLORER} alone and runs all its cells ...")
            open_explorers(group[:1])
            students[0].timings["alone"] = True
            cpu = CpuSampler().start()
            say(request.config, WHAT, f"the rush: {len(group) - 1} students open {EXPLORER} at once and run all "
                                      "its cells ...")
            open_explorers(group[1:])
            cpu.stop()
            report["cpu"] = cpu.summary()
            say(request.config, WHAT, f"every explorer is up; CPU during the rush: {report['cpu']}")

            # 3. everyone moves the Gamma-scale slider twice and flips the sign, all at the same time
            apps = [page.locator(".mrac-explorer").first for page in pages]
            figures = [app.locator(".mrac-figure").first for app in apps]
            handles = [app.locator(".mrac-gamma-scale .noUi-handle").first for app in apps]
            for handle in handles:
                handle.focus()
            for step in (1, 2):
                _all_at_once(pages, figures, [lambda h=h: h.press("ArrowLeft") for h in handles],
                             f"Gamma scale, step {step}", report, remaining_ms, WATCH_FIGURE)
            flips = [lambda a=a: a.locator(".mrac-sign-b button", has_text="-1").click() for a in apps]
            _all_at_once(pages, figures, flips, "s_b flip to -1", report, remaining_ms, WATCH_FIGURE)
            for app, student in zip(apps, students):
                status = app.locator(".mrac-status")
                sync_api.expect(status).to_contain_text("diverged at t =", timeout=remaining_ms())
                sync_api.expect(status).to_contain_text("implemented sign opposite to sgn b_p")
            for page, student in zip(pages, students):
                said = page.locator(".jp-OutputArea-output", has_text="mrac_lesson: compiling").count()
                assert said == 0, f"{student.name}'s notebook says it compiled a kernel ({said} outputs)"
            assert not any(outside), f"requests off the hub were made (and aborted): {[o[:3] for o in outside]}"

            # 4. what each student's kernel holds in memory, with the explorer moved
            import psutil

            for student in students:
                kernel = psutil.Process(student.timings["kernel_pid"])
                info = kernel.memory_full_info()
                student.timings.update(rss=info.rss, uss=info.uss)
        finally:
            browser.close()

    # 5. nothing was compiled: each student's cache is the admin's, copied, its indexes unchanged
    for student in students:
        root = student.home / ".cache" / "mrac_lesson" / "numba"
        copies = sorted(root.glob(f"{shared.name}-*"))
        assert len(copies) == 1, f"{student.name}: one copy of the shared cache expected in {root}, got {copies}"
        assert copies[0].stat().st_uid == student.uid and stat.S_IMODE(copies[0].stat().st_mode) == 0o700
        for rel, digest in manifest["files"].items():
            if rel.endswith(".nbi"):
                assert sha256(copies[0] / rel) == digest, \
                    f"{student.name}: {rel} changed: a kernel was compiled instead of loaded from the shared cache"

    # 6. no student can read or change another's copy (or cache)
    for i, intruder in enumerate(students):
        owner = students[(i + 1) % len(students)]
        target = owner.home / "mrac-lesson"
        before = sha256(target / "08_explorer.ipynb")
        for what, argv in (("read", ["cat", str(target / "08_explorer.ipynb")]),
                           ("list", ["ls", str(target)]),
                           ("change", ["sh", "-c", f"echo x >> '{target / '08_explorer.ipynb'}'"]),
                           ("add to", ["touch", str(target / "intruder.txt")]),
                           ("read the cache of", ["ls", str(owner.home / ".cache" / "mrac_lesson" / "numba" /
                                                           copies[0].name)])):
            proc = as_user(setpriv, intruder, argv)
            assert proc.returncode != 0 and "Permission denied" in proc.stderr, \
                f"{intruder.name} should not be able to {what} {owner.name}'s copy: {proc.stdout} {proc.stderr}"
        assert sha256(target / "08_explorer.ipynb") == before and not (target / "intruder.txt").exists()


def _step(page, folder, student, what, action):
    """``action()``; on failure, a screenshot of the page named in the error."""
    try:
        return action()
    except Exception as exc:
        shot = screenshot_on_failure(page, folder, f"{student.name}-{what}")
        raise AssertionError(f"{student.name}: {what} failed ({type(exc).__name__}: {str(exc)[:400]}); "
                             f"the page is in {shot}") from exc


def _wait(condition, seconds, message, page, folder, student, every=0.5):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(every)
    shot = screenshot_on_failure(page, folder, f"{student.name}-wait")
    raise AssertionError(f"{message} (waited {seconds:.0f} s; the page is in {shot}; terminal: "
                         f"{terminal_text(page)[-300:]!r})")


def _all_at_once(pages, figures, acts, what, report, remaining_ms, watch):
    """Arm every page's figure watcher, do every student's ``act`` in quick succession, then wait for each new
    figure; records ``(what, [ms from the press per student])``."""
    for figure in figures:
        figure.evaluate(watch)
    for act in acts:
        act()
    latencies = []
    for page in pages:
        page.wait_for_function("() => window.__mracChanged !== null", timeout=remaining_ms())
        changed, pressed = page.evaluate("() => [window.__mracChanged, window.__mracInput]")
        assert pressed is not None and pressed <= changed, f"{what}: the press should come before the new figure"
        latencies.append(changed - pressed)
    report["latency"].append((what, latencies))


@pytest.fixture(autouse=True)
def _print_the_figures(request):
    """After the test (passed or not), the measurements on the terminal: memory, first figure, latency, CPU."""
    yield
    report = getattr(request.node, "hub_report", None)
    if not report:
        return
    lines = [f"a class on one JupyterHub: {len(report['students'])} students, each in a browser of their own"]
    lines.append(f"  {'student':<14} {'kernel RSS':>11} {'USS':>9} {'figure after kernel start':>26} "
                 f"{'after Run All':>14}")
    for s in report["students"]:
        t = s.timings
        if "first_figure" not in t:
            continue
        lines.append(f"  {s.name:<14} {t.get('rss', 0) / 2**20:8.0f} MB {t.get('uss', 0) / 2**20:6.0f} MB "
                     f"{t['first_figure'] - t['kernel_start']:24.1f} s {t['first_figure'] - t['run_all']:12.1f} s"
                     + ("  (alone, before the rush)" if t.get("alone") else "  (in the rush)"))
    for what, latencies in report["latency"]:
        lines.append(f"  {what:<20} with all at once: " + " ".join(f"{ms:.0f}" for ms in latencies)
                     + f" ms (slowest {max(latencies):.0f} ms)")
    if report["cpu"]:
        lines.append(f"  CPU during the rush: {report['cpu']}")
    for line in lines:
        say(request.config, WHAT, line)
