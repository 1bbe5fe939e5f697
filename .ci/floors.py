"""The version floors of the direct dependencies, as a pip constraints file; and the one-list check.

    python .ci/floors.py [EXTRA ...]      prints `name==floor` for [project] dependencies and the
                                          extras named (default: every extra), following
                                          self-references such as "mrac-lesson[test]"
    python .ci/floors.py --check          only the checks below
    python .ci/floors.py --installed [EXTRA ...]
                                          the checks, then: every direct dependency ([project]
                                          dependencies and the extras named, default: every extra)
                                          is installed in this interpreter at exactly its floor

Either way it first checks that pyproject.toml is the one list of dependencies: every direct
dependency has a floor (`>=`, `~=` or `==`), and environment.txt names no package of its own
(only the project itself, `-e .[extra]`). A failed check exits 1 with the reason.

The floors job (`tox -e floors`, tox.ini) lets uv install environment.txt's packages on the oldest
supported Python with every direct dependency at its lowest allowed release, and `--installed`
proves that it did. The constraints this prints reproduce that install with pip:
`pip install -c <(python .ci/floors.py) -r environment.txt`. Standard library only, Python 3.10
included (no tomllib there: tomli or pip's vendored copy is used instead).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    try:
        import tomli as tomllib
    except ModuleNotFoundError:
        from pip._vendor import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
REQUIREMENT = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(?:\[([^\]]*)\])?\s*([^;]*?)\s*(?:;\s*(.+))?$")
FLOOR = re.compile(r"^\s*(>=|~=|===?)\s*([^\s,]+)\s*$")


def canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


class FloorError(Exception):
    pass


def load_project(path: Path = ROOT / "pyproject.toml") -> dict:
    with path.open("rb") as f:
        return tomllib.load(f)["project"]


def parse(req: str) -> tuple[str, list[str], str | None, str | None]:
    """(name, extras, floor, marker) of one PEP 508 requirement string."""
    m = REQUIREMENT.match(req)
    if not m or "@" in req.split(";")[0]:
        raise FloorError(f"cannot read the requirement {req!r} (write it as 'name>=floor')")
    name, extras, spec, marker = m.groups()
    floor = None
    for part in filter(None, (p.strip() for p in spec.split(","))):
        f = FLOOR.match(part)
        if f:
            floor = f.group(2)
    extras = [e.strip() for e in extras.split(",")] if extras else []
    return name, extras, floor, marker


def direct_requirements(project: dict, extras: list[str] | None = None) -> list[str]:
    """[project] dependencies plus the requirements of the extras (all when None), self-references followed."""
    optional = project.get("optional-dependencies", {})
    me = canonical(project["name"])
    todo = list(optional) if extras is None else list(extras)
    for extra in todo:
        if extra not in optional:
            raise FloorError(f"pyproject.toml has no extra {extra!r} (it has: {', '.join(optional)})")
    seen, reqs = set(), list(project.get("dependencies", []))
    while todo:
        extra = todo.pop(0)
        if extra in seen:
            continue
        seen.add(extra)
        for req in optional[extra]:
            name, sub, _, _ = parse(req)
            if canonical(name) == me:
                todo.extend(sub)
            else:
                reqs.append(req)
    return reqs


def floors(project: dict, extras: list[str] | None = None) -> list[str]:
    lines, problems, seen = [], [], {}
    for req in direct_requirements(project, extras):
        name, _, floor, marker = parse(req)
        if floor is None:
            problems.append(f"{req!r} has no floor: write it as '{name}>=LOWEST_TESTED_VERSION'")
            continue
        key = canonical(name)
        if key in seen and seen[key] != floor:
            problems.append(f"{name} is listed twice with different floors ({seen[key]} and {floor})")
        seen[key] = floor
        lines.append(f"{name}=={floor}" + (f"; {marker}" if marker else ""))
    if problems:
        raise FloorError("; ".join(problems))
    return list(dict.fromkeys(lines))


def check_environment(project: dict, path: Path = ROOT / "environment.txt") -> None:
    """environment.txt must install the project (an extra of it) and nothing else."""
    optional = project.get("optional-dependencies", {})
    installs_project = False
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        line = raw.split(" #")[0].strip()
        if not line or line.startswith("#"):
            continue
        m = re.fullmatch(r"(?:-e|--editable)?\s*\.(?:\[([^\]]*)\])?", line)
        if not m:
            raise FloorError(f"environment.txt:{number}: {line!r}: dependencies are listed in pyproject.toml "
                             "only (environment.txt just says '-e .[suite]'); move it there, with a floor")
        for extra in filter(None, (e.strip() for e in (m.group(1) or "").split(","))):
            if extra not in optional:
                raise FloorError(f"environment.txt:{number}: pyproject.toml has no extra {extra!r}")
        installs_project = True
    if not installs_project:
        raise FloorError("environment.txt does not install the project ('-e .[suite]')")


def check_installed(project: dict, extras: list[str] | None = None) -> list[str]:
    """``name floor`` lines, one per direct dependency (of the extras named, all when None), after checking
    each is installed at its floor."""
    from importlib import metadata

    lines, wrong = [], []
    for line in floors(project, extras):
        pin, _, marker = line.partition("; ")
        name, floor = pin.split("==")
        if marker and not _marker_holds(marker):
            lines.append(f"{name} {floor} (not for this interpreter: {marker})")
            continue
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            installed = None
        lines.append(f"{name} {floor}" + ("" if installed == floor else f" (installed: {installed})"))
        if installed is None or _release(installed) != _release(floor):
            wrong.append(f"{name} {installed or 'not installed'} (floor {floor})")
    if wrong:
        raise FloorError("direct dependencies not at their floors: " + ", ".join(wrong))
    return lines


def _release(version: str) -> tuple[int, ...]:
    """The release numbers of a version, trailing zeros dropped: '1.24' and '1.24.0' are one release."""
    numbers = [int(part) for part in re.match(r"\d+(?:\.\d+)*", version).group(0).split(".")]
    while len(numbers) > 1 and numbers[-1] == 0:
        numbers.pop()
    return tuple(numbers)


def _marker_holds(marker: str) -> bool:
    try:
        from packaging.markers import Marker
    except ModuleNotFoundError:  # (pytest brings packaging into every test environment)
        raise FloorError(f"cannot evaluate the marker {marker!r} without the package 'packaging'") from None
    return Marker(marker).evaluate()


def main(argv: list[str]) -> int:
    try:
        project = load_project()
        check_environment(project)
        if argv == ["--check"]:
            floors(project)
            return 0
        if argv[:1] == ["--installed"]:
            lines = check_installed(project, argv[1:] or None)
            print(f"Every direct dependency at its floor ({len(lines)}): " + "; ".join(lines))
            return 0
        print("# Generated by .ci/floors.py from pyproject.toml: every direct dependency at its floor.")
        print("\n".join(floors(project, argv or None)))
    except FloorError as exc:
        print(f".ci/floors.py: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
