#!/usr/bin/env bash
# kcf as a real package (issue 10): build the wheel, install it with its dependencies (from PyPI, through
# pip's cache) into a fresh virtualenv, and run kcf from a folder outside the clone, where nothing can be
# found relative to the checkout. Needs Java and libowlapi-java (scripts/setup.sh) for `kcf validate`.
#
#   bash scripts/wheel_smoke.sh            # PYTHON=python3.12 bash scripts/wheel_smoke.sh for another one
#
# Fails on a setuptools deprecation warning in the build, on a shipped file missing from the wheel, on a
# command that fails, and on kcf writing into its installed package (its __pycache__ folders excepted: Python's
# bytecode and numba's compiled kernels, which numba keeps in ~/.cache/numba when site-packages is read-only).
set -euo pipefail
clone="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
python="${PYTHON:-python3}"
work="$(cd "$(mktemp -d "${TMPDIR:-/tmp}/kcf-wheel-smoke.XXXXXX")" && pwd -P)"
trap 'rm -rf "$work"' EXIT
unset PYTHONPATH
started=$SECONDS

say() { echo "wheel-smoke: $* ($((SECONDS - started)) s)"; }
fail() { echo "wheel-smoke: FAILED: $*" >&2; exit 1; }
# check NAME COMMAND...: run it with its output in a log, shown only when it fails.
check() {
  local name="$1"; shift
  "$@" > "$work/$name.log" 2>&1 || { cat "$work/$name.log" >&2; fail "$name: $*"; }
  say "ok: $name"
}

# Build from a copy of the files git knows (tracked, or new and not ignored): a stale build/ of the clone
# cannot leak into the wheel, and the clone gets no build/ or kcf.egg-info. tar keeps kcf/_shipped's links.
mkdir "$work/src" "$work/outside"
if git -C "$clone" rev-parse --is-inside-work-tree > /dev/null 2>&1; then
  git -C "$clone" ls-files -z --cached --others --exclude-standard \
    | tar -C "$clone" --null --ignore-failed-read -T - -cf - | tar -xf - -C "$work/src"
else  # an unpacked archive of the project
  tar -C "$clone" --exclude=./.venv --exclude=./build --exclude=./runs --exclude='*.egg-info' -cf - . \
    | tar -xf - -C "$work/src"
fi

"$python" -m venv "$work/venv"
venv_python="$work/venv/bin/python"
"$venv_python" -m pip wheel "$work/src" -w "$work/dist" --no-deps -v > "$work/build.log" 2>&1 \
  || { cat "$work/build.log" >&2; fail "pip wheel"; }
# (the file lists of the build are left out: a shipped check is named deprecated-reference.rq)
if grep -i "deprecat" "$work/build.log" | grep -vE "^\s*(copying|adding) " >&2; then
  fail "the build printed deprecation warnings (above)"
fi
wheel="$(echo "$work"/dist/kcf-*.whl)"
say "built $(basename "$wheel")"

"$venv_python" - "$wheel" "$work/src" <<'EOF' || fail "the wheel does not carry every shipped file"
import sys, zipfile
from pathlib import Path

wheel, source = sys.argv[1], Path(sys.argv[2])
carried = {name for name in zipfile.ZipFile(wheel).namelist() if name.startswith("kcf/_shipped/")}
shipped = {
    f"kcf/_shipped/{path.relative_to(source).as_posix()}"
    for folder in ("ontologies", "queries", "experiments", "tools")
    for path in (source / folder).rglob("*")
    if path.is_file()
}
# the package's own data: the repository's queries and the web pages' templates (kcf serve)
every = set(zipfile.ZipFile(wheel).namelist())
data = {
    path.relative_to(source).as_posix()
    for folder in ("kcf/knowledge/queries", "kcf/knowledge/templates")
    for path in (source / folder).rglob("*")
    if path.is_file()
}
if not any(name.startswith("kcf/knowledge/templates/") for name in data):
    print("no web page templates in the source", file=sys.stderr)
    sys.exit(1)
for name in sorted(data - every):
    print(f"missing from the wheel: {name}", file=sys.stderr)
if data - every:
    sys.exit(1)
for name in sorted(shipped - carried):
    print(f"missing from the wheel: {name}", file=sys.stderr)
for name in sorted(carried - shipped):
    print(f"in the wheel but not in git: {name}", file=sys.stderr)
if shipped != carried:
    sys.exit(1)
print(f"wheel-smoke: the wheel carries the {len(shipped)} shipped files and {len(data)} package data files")
EOF

# --no-compile: no bytecode for the whole dependency tree up front (it halves the install time); Python
# compiles what is imported.
"$venv_python" -m pip install -q --no-compile "$wheel" > "$work/install.log" 2>&1 \
  || { cat "$work/install.log" >&2; fail "pip install"; }
say "installed into a fresh venv"

cd "$work/outside"
# From here on the caches (the Java tools, compiled from the wheel's sources) start empty; set after pip, whose
# cache is under XDG_CACHE_HOME too.
export XDG_CACHE_HOME="$work/cache"
kcf="$work/venv/bin/kcf"
package="$("$venv_python" -c 'import kcf, pathlib; print(pathlib.Path(kcf.__file__).resolve().parent)')"
case "$package" in "$work/venv/"*) ;; *) fail "kcf is imported from $package, not the fresh venv";; esac
shipped="$package/_shipped"
before="$(cd "$package" && find . -type f | sort)"

check agents "$kcf" agents
check resolve "$kcf" resolve --source hunter1 --target hunter3 --source-task 2v1 --target-task 3v1
grep -q "ontologies: $shipped/ontologies" "$work/resolve.log" || fail "resolve did not use the wheel's ontologies"
check resolve-own-ontologies "$kcf" resolve --ontologies "$clone/ontologies" \
  --source hunter2 --target hunter1 --source-task 2v1 --target-task 2v1
check validate "$kcf" validate "$clone/ontologies"
check run "$kcf" run "$shipped/experiments/self_transfer.yaml" --out runs/smoke --quiet --jobs 1 \
  --seeds 1 --episodes 20 --source-episodes 20 --window 5
[ -s runs/smoke/report.md ] || fail "kcf run wrote no report"

written="$(comm -13 <(echo "$before") <(cd "$package" && find . -type f | sort) | grep -v '/__pycache__/' || true)"
[ -z "$written" ] || fail "kcf wrote into its installed package: $written"
say "passed"
