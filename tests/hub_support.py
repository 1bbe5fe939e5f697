"""Helpers of the JupyterHub test (``test_hub.py``): the README's admin block, the class's accounts, the
processes of a student, the machine's CPU, and what a student does in the browser.

Everything here is bounded: every wait has a deadline and every loop a count, so that a hub that hangs
fails the test instead of holding it. Processes are ended by their id (a process group the test started,
or the processes of an account the test created), never by name.
"""

from __future__ import annotations

import hashlib
import os
import re
import secrets
import shlex
import shutil
import signal
import socket
import subprocess
import threading
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BEGIN, END = "<!-- hub-admin:begin -->", "<!-- hub-admin:end -->"
#: The values the test gives the block, named at its top, in this order.
BLOCK_VARIABLES = ("WHEEL", "PREFIX", "PYTHON", "PORT", "CLASS")
_ASSIGNMENT = re.compile(r"^([A-Z][A-Z0-9_]*)=(\S*)(\s+#.*)?$")


# --- the README's block ----------------------------------------------------------------------------------------

def admin_block(text: str) -> str:
    """The one fenced ``bash`` block between the README's hub-admin markers."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise AssertionError(f"README.md should hold the markers {BEGIN} and {END} once each, in this order")
    inside = text[text.index(BEGIN) + len(BEGIN):text.index(END)]
    blocks = re.findall(r"^```bash\n(.*?)^```$", inside, flags=re.S | re.M)
    if len(blocks) != 1:
        raise AssertionError(f"between the hub-admin markers README.md should hold one ```bash block, got {len(blocks)}")
    return blocks[0]


def block_with_values(block: str, values: dict) -> str:
    """The block with its top assignments (``NAME=value  # comment``) given ``values``; the rest unchanged."""
    lines = block.splitlines()
    names = []
    for i, line in enumerate(lines):
        match = _ASSIGNMENT.match(line)
        if match is None:
            break
        names.append(match.group(1))
        lines[i] = f"{match.group(1)}={shlex.quote(str(values[match.group(1)]))}" if match.group(1) in values else line
    if tuple(names) != BLOCK_VARIABLES:
        raise AssertionError(f"the README's admin block should start by naming {', '.join(BLOCK_VARIABLES)}, "
                             f"got {', '.join(names) or 'nothing'}")
    return "\n".join(lines) + "\n"


# --- ports, processes, accounts --------------------------------------------------------------------------------

def free_ports(count: int = 3, attempts: int = 50) -> int:
    """A port ``p`` such that ``p .. p + count - 1`` are all free on 127.0.0.1 (the hub uses three)."""
    for _ in range(attempts):
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            first = probe.getsockname()[1]
        if first + count > 65535:
            continue
        held = []
        try:
            for port in range(first, first + count):
                s = socket.socket()
                held.append(s)
                s.bind(("127.0.0.1", port))
            return first
        except OSError:
            continue
        finally:
            for s in held:
                s.close()
    raise RuntimeError(f"no {count} consecutive free ports on 127.0.0.1 in {attempts} attempts")


def processes_of(uid: int):
    """The processes of the account ``uid`` (psutil)."""
    import psutil

    found = []
    for proc in psutil.process_iter(["uids"]):
        try:
            if proc.info["uids"] is not None and proc.info["uids"].real == uid:
                found.append(proc)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return found


def kernels_of(uid: int):
    """The ipykernel processes of the account ``uid``, oldest first."""
    import psutil

    kernels = []
    for proc in processes_of(uid):
        try:
            if any("ipykernel" in part for part in proc.cmdline()):
                kernels.append(proc)
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return sorted(kernels, key=lambda p: p.create_time())


def end_processes_of(uid: int, grace: float = 10.0) -> int:
    """SIGTERM, then SIGKILL after ``grace`` seconds, every process of the account ``uid``; returns how many."""
    import psutil

    procs = processes_of(uid)
    for proc in procs:
        try:
            proc.terminate()
        except psutil.NoSuchProcess:
            pass
    _gone, alive = psutil.wait_procs(procs, timeout=grace)
    for proc in alive:
        try:
            proc.kill()
        except psutil.NoSuchProcess:
            pass
    psutil.wait_procs(alive, timeout=grace)
    return len(procs)


def end_process_group(proc: subprocess.Popen, grace: float = 30.0) -> None:
    """End the process group of ``proc`` (started with ``start_new_session``): SIGTERM, then SIGKILL."""
    # SIGTERM while the hub runs; then SIGKILL for what is left of the group (the proxy, a child of the hub)
    for sig in ((signal.SIGTERM,) if proc.poll() is None else ()) + (signal.SIGKILL,):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=grace)
        except subprocess.TimeoutExpired:
            pass


@dataclass
class Student:
    name: str
    password: str
    uid: int
    gid: int
    home: Path
    timings: dict = field(default_factory=dict)


class Accounts:
    """A Unix group and ``n`` system accounts in it, with random passwords (``useradd -m``, ``chpasswd``).

    :meth:`remove` ends every process of the accounts and deletes them (``userdel -r``) and the group; it is
    safe to call after a partial :meth:`create`.
    """

    def __init__(self, n: int, tag: str | None = None):
        tag = tag or secrets.token_hex(3)
        self.group = f"mrac{tag}"
        self.names = [f"mrac{tag}s{i + 1}" for i in range(n)]
        self.students: list[Student] = []
        self._made: list[str] = []
        self._group_made = False

    def create(self) -> list[Student]:
        import pwd

        _run(["groupadd", self.group])
        self._group_made = True
        for name in self.names:
            _run(["useradd", "--create-home", "--gid", self.group, "--shell", "/bin/bash", name])
            self._made.append(name)
            password = secrets.token_urlsafe(18)
            _run(["chpasswd"], input=f"{name}:{password}\n")
            entry = pwd.getpwnam(name)
            self.students.append(Student(name, password, entry.pw_uid, entry.pw_gid, Path(entry.pw_dir)))
        return self.students

    def remove(self) -> list[str]:
        """Remove what :meth:`create` made; returns the problems met (none expected)."""
        import pwd

        problems = []
        for name in reversed(self._made):
            try:
                uid = pwd.getpwnam(name).pw_uid
            except KeyError:
                continue
            end_processes_of(uid)
            proc = subprocess.run(["userdel", "--remove", name], capture_output=True, text=True, timeout=60)
            if proc.returncode not in (0, 12):  # 12: the home could not be removed (reported below)
                problems.append(f"userdel {name}: exit {proc.returncode}: {proc.stderr.strip()}")
        self._made.clear()
        if self._group_made:
            proc = subprocess.run(["groupdel", self.group], capture_output=True, text=True, timeout=60)
            if proc.returncode != 0:
                problems.append(f"groupdel {self.group}: {proc.stderr.strip()}")
            self._group_made = False
        for student in self.students:
            if student.home.exists():
                shutil.rmtree(student.home, ignore_errors=True)
        return problems


def _run(argv, input=None):
    proc = subprocess.run(argv, input=input, capture_output=True, text=True, timeout=60)
    if proc.returncode != 0:
        raise RuntimeError(f"{argv[0]} failed (exit {proc.returncode}): {proc.stderr.strip()}")
    return proc


def as_user(setpriv: str, student: Student, argv, timeout: float = 60):
    """Run ``argv`` as ``student`` (their uid, gid and groups, nothing of root's); a CompletedProcess."""
    prefix = [setpriv, f"--reuid={student.uid}", f"--regid={student.gid}", "--init-groups", "--"]
    env = {"PATH": "/usr/local/bin:/usr/bin:/bin", "HOME": str(student.home), "LC_ALL": "C.UTF-8"}
    return subprocess.run(prefix + list(argv), capture_output=True, text=True, timeout=timeout, env=env,
                          cwd=student.home)


def student_python(setpriv: str, student: Student, minimum=(3, 10)) -> str | None:
    """A Python the student can run, with ``venv`` and ``ensurepip`` (what the README's PYTHON must be)."""
    seen = set()
    candidates = ["/usr/bin/python3"] + [shutil.which(f"python3.{minor}") or "" for minor in range(20, 9, -1)]
    for path in candidates:
        if not path or not os.path.isfile(path) or os.path.realpath(path) in seen:
            continue
        seen.add(os.path.realpath(path))
        probe = ("import sys, venv, ensurepip; "
                 f"print(sys.version_info[:2] >= {tuple(minimum)!r})")
        try:
            proc = as_user(setpriv, student, [path, "-c", probe], timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if proc.returncode == 0 and proc.stdout.strip() == "True":
            return path
    return None


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def wait_for_url(url: str, deadline: float, alive=lambda: True, every: float = 1.0) -> bool:
    """Poll ``url`` until it answers 200 (True), ``deadline`` (``time.monotonic()``) passes or ``alive()`` turns
    False (False)."""
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(url, timeout=5) as reply:
                if reply.status == 200:
                    return True
        except OSError:
            pass
        if not alive():
            return False
        time.sleep(every)
    return False


class CpuSampler:
    """The machine's CPU use, sampled every ``every`` seconds in a thread, between :meth:`start` and :meth:`stop`."""

    def __init__(self, every: float = 0.5, limit: int = 7200):
        self.every, self.limit = every, limit
        self.samples: list[float] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self.started = self.stopped = None

    def _loop(self):
        import psutil

        psutil.cpu_percent(None)
        while not self._stop.wait(self.every) and len(self.samples) < self.limit:
            self.samples.append(psutil.cpu_percent(None))

    def start(self):
        self.started = time.monotonic()
        self._thread.start()
        return self

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=10)
        self.stopped = time.monotonic()
        return self

    def summary(self) -> str:
        if not self.samples:
            return "no samples"
        mean = sum(self.samples) / len(self.samples)
        busy = sum(s >= 95 for s in self.samples) / len(self.samples)
        cores = os.cpu_count() or 1
        return (f"mean {mean:.0f} %, peak {max(self.samples):.0f} % of {cores} cores over "
                f"{self.stopped - self.started:.0f} s ({busy:.0%} of the samples at >= 95 %); load average at the "
                f"end {os.getloadavg()[0]:.1f}")


# --- a student in the browser ----------------------------------------------------------------------------------

#: Installed in every page: the wall-clock time (ms) at which the explorer's canvas first painted a picture.
FIRST_FIGURE = """(() => {
    window.__mracFirstFigure = null;
    const look = () => {
        if (window.__mracFirstFigure !== null) { return; }
        for (const el of document.querySelectorAll('.mrac-figure [data-frame]')) {
            if (Number(el.getAttribute('data-frame')) >= 1) { window.__mracFirstFigure = Date.now(); return; }
        }
    };
    const start = () => new MutationObserver(look).observe(document.documentElement,
        {subtree: true, childList: true, attributes: true, attributeFilter: ['data-frame']});
    if (document.documentElement) { start(); } else { document.addEventListener('DOMContentLoaded', start); }
})();"""


def login(page, base: str, student: Student) -> None:
    """Fill in and send the hub's login form (the server then spawns)."""
    page.goto(f"{base}/hub/login", wait_until="domcontentloaded")
    page.fill("input[name=username]", student.name)
    page.fill("input[name=password]", student.password)
    page.locator("#login_submit, form [type=submit]").first.click()


def wait_for_lab(page, student: Student, timeout_ms: float) -> None:
    """Wait until the student's JupyterLab has loaded (the launcher is shown)."""
    page.wait_for_url(re.compile(rf"/user/{re.escape(student.name)}/lab"), timeout=timeout_ms)
    page.wait_for_selector(".jp-Launcher", timeout=timeout_ms)


def type_in_new_terminal(page, command: str, timeout_ms: float) -> None:
    """Open a terminal from the launcher and type ``command`` into it, then Enter."""
    page.locator(".jp-LauncherCard", has_text="Terminal").first.click()
    terminal = page.locator(".jp-Terminal").last
    terminal.wait_for(state="visible", timeout=timeout_ms)
    page.wait_for_selector(".jp-Terminal .xterm-helper-textarea", state="attached", timeout=timeout_ms)
    terminal.click()
    page.keyboard.type(command)
    page.keyboard.press("Enter")


def terminal_text(page) -> str:
    """What the last terminal shows, when xterm renders it as text (empty otherwise)."""
    rows = page.locator(".jp-Terminal .xterm-rows").last
    try:
        return rows.inner_text(timeout=2_000)
    except Exception:  # noqa: BLE001 - a canvas renderer holds no text
        return ""


def run_all_cells(page, timeout_ms: float) -> float:
    """Once the kernel is idle: Run -> Run All Cells. Returns the wall-clock time of the click."""
    page.locator(".jp-Notebook").first.wait_for(state="visible", timeout=timeout_ms)
    page.locator(".jp-StatusBar-Item", has_text="Idle").first.wait_for(state="visible", timeout=timeout_ms)
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    clicked = time.time()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
    return clicked


def screenshot_on_failure(page, folder: Path, name: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.png"
    try:
        page.screenshot(path=str(path), full_page=True)
    except Exception:  # noqa: BLE001 - a page that cannot be shot leaves no picture, the failure still stands
        pass
    return path
