"""A JupyterHub for one class on one machine: ``mrac-lesson hub-config [--port PORT] [--group GROUP] ...``.

Writes, into the environment the package is installed in (``sys.prefix``, the admin's shared install), the
three files such a hub needs, and prints how to start it:

``etc/jupyterhub/jupyterhub_config.py``
    JupyterHub with its default authenticator (PAM: the students log in with their system accounts, those
    of the Unix group ``--group``) and its local spawner (each student's server and kernels run as that
    student, in their home folder, with this environment's ``bin`` first on ``PATH``, so that a terminal
    finds ``mrac-lesson``). The hub listens on ``http://IP:PORT``; the proxy's API and the hub's own API use
    the next two ports on 127.0.0.1. configurable-http-proxy is the one the admin installed with ``npm
    install --prefix <sys.prefix>/share/mrac_lesson/proxy configurable-http-proxy`` (``--proxy`` names
    another). The hub's database, cookie secret and pid file go to ``--state`` (default
    ``<sys.prefix>/var/lib/mrac_lesson-hub``, mode 0700).
``etc/jupyter/jupyter_server_config.json`` (merged into one already there)
    the students' servers start a terminal's shell as ``/bin/bash`` rather than a login shell (a login
    shell reads ``/etc/profile``, which on Debian resets ``PATH`` and so hides this environment's commands).
    The file itself, not a ``jupyter_server_config.d`` folder: the server reads only the extensions that
    are switched on from the files of that folder.
``share/jupyter/lab/settings/overrides.json``
    JupyterLab does not fetch news or check for updates (a classroom network may have no way out).

A shared cache other than the default (``mrac-lesson warm-cache --dest DIR``) is passed to the students'
kernels with ``--shared-cache DIR``. Exit status: 0 written; 2 bad input or a file that cannot be written.
Standard library only (the package's own numeric code is not imported).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from ..core.numba_cache import SHARED_ENV  # (a constant: importing it imports no numeric code)
from ..files import write_atomically

__all__ = ["main", "render", "hub_config_path"]

EXIT_OK, EXIT_BAD_INPUT = 0, 2

_TEMPLATE = '''"""JupyterHub for an mrac-lesson class (written by `mrac-lesson hub-config`; run it again rather than edit)."""

import os

PREFIX = {prefix!r}  # the shared install: students read it, only the admin writes it
STATE = {state!r}  # the hub's database, cookie secret and pid file (mode 0700)

c = get_config()  # noqa: F821  (JupyterHub's config loader defines it)

# Where the hub listens; the proxy's API and the hub's own API take the next two ports, on the loopback.
c.JupyterHub.bind_url = "http://{ip}:{port}"
c.ConfigurableHTTPProxy.api_url = "http://127.0.0.1:{api_port}"
c.JupyterHub.hub_bind_url = "http://127.0.0.1:{hub_port}"
c.ConfigurableHTTPProxy.command = [{proxy!r}]
c.ConfigurableHTTPProxy.pid_file = os.path.join(STATE, "jupyterhub-proxy.pid")
c.JupyterHub.db_url = "sqlite:///" + os.path.join(STATE, "jupyterhub.sqlite")
c.JupyterHub.cookie_secret_file = os.path.join(STATE, "jupyterhub_cookie_secret")

# The students log in with their own system accounts (PAM), those of one Unix group.
c.JupyterHub.authenticator_class = "pam"
c.PAMAuthenticator.allowed_groups = {{{group!r}}}

# Each student's server runs as that student, from this environment, in their home folder.
c.JupyterHub.spawner_class = "localprocess"
c.Spawner.cmd = [os.path.join(PREFIX, "bin", "jupyterhub-singleuser")]
c.Spawner.default_url = "/lab"
c.Spawner.notebook_dir = "~"
c.Spawner.environment = {environment}
# a room of students logging in at once: the servers start slowly on a loaded machine
c.Spawner.start_timeout = 300
c.Spawner.http_timeout = 300
'''


def hub_config_path(prefix: str | None = None) -> Path:
    """``<prefix>/etc/jupyterhub/jupyterhub_config.py`` (the file ``jupyterhub -f`` is given)."""
    return Path(sys.prefix if prefix is None else prefix) / "etc" / "jupyterhub" / "jupyterhub_config.py"


def render(prefix: str, *, port: int = 8000, ip: str = "127.0.0.1", group: str = "students",
           state: str | None = None, proxy: str | None = None, shared_cache: str | None = None) -> str:
    """The text of ``jupyterhub_config.py`` for an install at ``prefix``."""
    environment = {"PATH": os.pathsep.join([os.path.join(prefix, "bin"), "/usr/local/bin", "/usr/bin", "/bin"])}
    if shared_cache:
        environment[SHARED_ENV] = shared_cache
    return _TEMPLATE.format(
        prefix=prefix, state=state or os.path.join(prefix, "var", "lib", "mrac_lesson-hub"), ip=ip, port=port,
        api_port=port + 1, hub_port=port + 2, group=group,
        proxy=proxy or os.path.join(prefix, "share", "mrac_lesson", "proxy", "node_modules", ".bin",
                                    "configurable-http-proxy"),
        environment=json.dumps(environment, indent=4).replace("\n}", ",\n}"))


_SERVER_CONFIG = {"ServerApp": {"terminado_settings": {"shell_command": ["/bin/bash"]}}}
_LAB_OVERRIDES = {"@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": False}}


def _merged_json(path: Path, extra: dict) -> str:
    """``extra`` merged into the JSON object at ``path`` (one level deep), as text."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict):
            data = {}
    except (OSError, ValueError):
        data = {}
    for key, value in extra.items():
        data[key] = {**data.get(key, {}), **value} if isinstance(data.get(key), dict) else value
    return json.dumps(data, indent=1, sort_keys=True) + "\n"


def _port(text: str) -> int:
    value = int(text)
    if not 1 <= value <= 65533:
        raise argparse.ArgumentTypeError(f"must be 1-65533 (the next two ports are used too), got {value}")
    return value


def main(argv=None, prog: str = "mrac-lesson hub-config") -> int:
    """``mrac-lesson hub-config``; returns the exit status."""
    parser = argparse.ArgumentParser(
        prog=prog, allow_abbrev=False,
        description="Write the configuration of a JupyterHub for one class into this environment "
                    f"({sys.prefix}): PAM logins of one Unix group, each student's server run as that student.",
        epilog="Exit status: 0 written; 2 bad input or a file that cannot be written.")
    parser.add_argument("--port", type=_port, default=8000, help="the hub's port (default: %(default)s); the next "
                                                                 "two are the proxy's API and the hub's own")
    parser.add_argument("--ip", default="127.0.0.1", help="the address the hub listens on (default: %(default)s; "
                                                          "serve it to the class through your web server's https)")
    parser.add_argument("--group", default="students", help="the Unix group whose members may log in "
                                                            "(default: %(default)s)")
    parser.add_argument("--state", metavar="DIR", help="the hub's database and secrets (default: "
                                                       "<sys.prefix>/var/lib/mrac_lesson-hub)")
    parser.add_argument("--proxy", metavar="PATH", help="configurable-http-proxy (default: the one under "
                                                        "<sys.prefix>/share/mrac_lesson/proxy)")
    parser.add_argument("--shared-cache", metavar="DIR", help=f"the students' {SHARED_ENV} (only for a "
                                                              "mrac-lesson warm-cache --dest other than the default)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return EXIT_OK if exc.code in (0, None) else EXIT_BAD_INPUT
    prefix = sys.prefix
    state = Path(args.state).expanduser().absolute() if args.state else Path(prefix) / "var" / "lib" / \
        "mrac_lesson-hub"
    config = hub_config_path(prefix)
    server = Path(prefix) / "etc" / "jupyter" / "jupyter_server_config.json"
    overrides = Path(prefix) / "share" / "jupyter" / "lab" / "settings" / "overrides.json"
    try:
        state.mkdir(parents=True, exist_ok=True)
        state.chmod(0o700)
        for path in (config, server, overrides):
            path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(config, render(prefix, port=args.port, ip=args.ip, group=args.group, state=str(state),
                                        proxy=args.proxy, shared_cache=args.shared_cache), permissions=0o644)
        write_atomically(server, _merged_json(server, _SERVER_CONFIG), permissions=0o644)
        write_atomically(overrides, _merged_json(overrides, _LAB_OVERRIDES), permissions=0o644)
    except OSError as exc:
        print(f"{prog}: error: cannot write {exc.filename or prefix}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"JupyterHub configuration: {config} (also {server} and {overrides})")
    print(f"Start the hub (as root): {Path(prefix) / 'bin' / 'jupyterhub'} -f {config}")
    print(f"The class logs in at http://{args.ip}:{args.port} (members of the group {args.group!r})")
    return EXIT_OK
