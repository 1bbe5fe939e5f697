#!/usr/bin/env bash
# One side job of .ci/run: the unit, property and CLI tests on another interpreter.
#
#   .ci/side_job.sh NAME PYTHON newest|floors WORKDIR
#
# Copies the work tree to WORKDIR/NAME/src (so the jobs share no numba cache, egg-info or
# .pytest_cache with each other or with the main job), makes a fresh venv WORKDIR/NAME/venv with
# PYTHON, installs environment.txt into it (with `floors`: every direct dependency pinned to its
# floor by .ci/floors.py) and runs tests/ without the notebook and browser tests.
# Writes WORKDIR/NAME.status: "<exit code> <install seconds> <test seconds> <pytest's closing line>".
set -uo pipefail

name=$1 python=$2 mode=$3 work=$4
root=$(cd "$(dirname "$0")/.." && pwd)
dir=$work/$name
status=$work/$name.status
install_s=0 test_s=0 summary=""
finish() {
    times >"$dir/times" 2>/dev/null  # (not in $(...): a subshell has no children to count)
    echo "$name: exit $1, install ${install_s}s, tests ${test_s}s; CPU time (user, system) of its processes:" \
        "$(tail -n 1 "$dir/times" 2>/dev/null)"
    echo "$1 $install_s $test_s ${summary:-(no test summary)}" >"$status"
    exit "$1"
}
step() { echo "+ $*" >&2; "$@" || { echo "$name: failed: $*"; finish 1; }; }

echo "$name: $("$python" -VV) ($mode releases)"
mkdir -p "$dir/src"
# the files git would see (tracked, plus new ones not ignored); a plain copy outside a git checkout
if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    (cd "$root" && git ls-files -z --cached --others --exclude-standard \
        | tar --null --ignore-failed-read -T - -cf -) 2>/dev/null | tar -xf - -C "$dir/src" || finish 1
else
    tar -C "$root" --exclude=./.venv --exclude=./.git -cf - . | tar -xf - -C "$dir/src" || finish 1
fi
cd "$dir/src" || finish 1

t0=$SECONDS
pip_args=(--only-binary=:all: --no-compile -r environment.txt)
if [[ $mode == floors ]]; then
    step python3 .ci/floors.py >"$dir/floors.txt"
    echo "--- constraints (.ci/floors.py)"; cat "$dir/floors.txt"; echo "---"
    pip_args=(-c "$dir/floors.txt" "${pip_args[@]}")
fi
step "$python" -m venv "$dir/venv"
py=$dir/venv/bin/python
step "$py" -m pip install -q --upgrade pip
step timeout 1200 "$py" -m pip install -q "${pip_args[@]}"
"$py" -m pip list --format=freeze 2>/dev/null
step "$py" -m pip check
install_s=$((SECONDS - t0))

t0=$SECONDS
# (the read-only and shared-install tests build a wheel, compile cold and run the notebooks; the browser
# tests need chromium: the full run has them all)
timeout 1200 "$py" -m pytest tests --ignore=tests/test_browser.py --ignore=tests/test_voila.py \
    --ignore=tests/test_notebooks_fresh.py --ignore=tests/test_readonly_install.py \
    --ignore=tests/test_shared_install.py -p no:cacheprovider 2>&1 | tee "$dir/pytest.log"
rc=${PIPESTATUS[0]}
test_s=$((SECONDS - t0))
summary=$(grep -E '^=+ .*(passed|failed|error|no tests ran).* =+$' "$dir/pytest.log" | tail -n 1)
finish "$rc"
