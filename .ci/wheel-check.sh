#!/usr/bin/env bash
# Packaged the way users install it (issue 21): build hinav's and hinav-benchmarks' sdists
# and wheels (python -m build), check them (twine check --strict), install the wheels as
# `hinav[benchmarks]` into a fresh venv in a temporary folder with no shared/ above it, and
# smoke-test the installed `hinav` there, with no PYTHONPATH and no HINAV_DATA_DIR.
# `make wheel-check` runs it; `.ci/run` calls that after `make test`.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/.." && pwd)
PYTHON=${PYTHON:-python3}
CONSTRAINTS="$ROOT/constraints.txt"
unset PYTHONPATH HINAV_DATA_DIR  # the installed wheel, not the checkout, finds its data

WORK=$(mktemp -d "${TMPDIR:-/tmp}/hinav-wheel-check.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
fail() { echo "wheel-check: FAILED: $*" >&2; exit 1; }
step() { echo "wheel-check: [${SECONDS}s] $*"; }

dir=$WORK
while [ "$dir" != / ]; do
    [ -e "$dir/shared" ] && fail "$dir/shared exists above the temporary folder"
    dir=$(dirname "$dir")
done

# a copy of the checkout's files (tracked and new, not ignored): builds leave nothing here
step "copying the sources"
mkdir "$WORK/src"
(cd "$ROOT" && git ls-files -z --cached --others --exclude-standard \
    | xargs -0 -I{} sh -c 'test -e "{}" && printf "%s\0" "{}"' \
    | tar --null -T - -cf -) | tar -C "$WORK/src" -xf -

step "building the sdists and wheels"
"$PYTHON" -m venv "$WORK/tools"
"$WORK/tools/bin/python" -m pip install --quiet -c "$CONSTRAINTS" build twine
DIST=$WORK/dist
"$WORK/tools/bin/python" -m build --outdir "$DIST" "$WORK/src" > "$WORK/build-hinav.log" 2>&1 \
    || { cat "$WORK/build-hinav.log"; fail "python -m build (hinav)"; }
"$WORK/tools/bin/python" -m build --outdir "$DIST" "$WORK/src/packages/hinav-benchmarks" \
    > "$WORK/build-data.log" 2>&1 || { cat "$WORK/build-data.log"; fail "python -m build (data)"; }
ls -l "$DIST"
"$WORK/tools/bin/python" -m twine check --strict "$DIST"/*

VERSION=$("$WORK/tools/bin/python" -c 'import tomllib, sys
print(tomllib.load(open(sys.argv[1], "rb"))["project"]["version"])' "$WORK/src/pyproject.toml")
WHEEL="$DIST/hinav-$VERSION-py3-none-any.whl"
DATA_WHEEL="$DIST/hinav_benchmarks-$VERSION-py3-none-any.whl"
[ -f "$WHEEL" ] || fail "no $WHEEL"
[ -f "$DATA_WHEEL" ] || fail "no $DATA_WHEEL"
"$WORK/tools/bin/python" - "$WHEEL" "$DATA_WHEEL" <<'PY'
import sys, zipfile
hinav, data = (set(zipfile.ZipFile(p).namelist()) for p in sys.argv[1:3])
assert not any(n.startswith("hinav_benchmarks/") for n in hinav), "data in hinav's wheel"
assert "hinav/data/maps/depot.yaml" in hinav and "hinav/py.typed" in hinav
for need in ("barn/LICENSE", "barn/README.md", "barn/derived/barn_index.csv",
             "mrpb/LICENSE", "mrpb/README.md", "mrpb/mrpb_start_goal.csv",
             "ros_maps/LICENSE-Apache-2.0.txt", "ros_maps/README.md", "PROVENANCE.md"):
    assert f"hinav_benchmarks/{need}" in data, need
licences = [n for n in data if ".dist-info/licenses/" in n]
assert len(licences) == 3, licences
print(f"wheel contents ok: hinav {len(hinav)} files, hinav-benchmarks {len(data)} files")
PY

step "installing hinav[benchmarks] into a fresh venv"
"$PYTHON" -m venv "$WORK/venv"
"$WORK/venv/bin/python" -m pip install --quiet -c "$CONSTRAINTS" "$WHEEL[benchmarks]" "$DATA_WHEEL"
HINAV="$WORK/venv/bin/hinav"
mkdir "$WORK/run"
cd "$WORK/run"

step "hinav --version"
[ "$("$HINAV" --version)" = "hinav $VERSION" ] || fail "hinav --version: $("$HINAV" --version)"

step "hinav list"
"$HINAV" list > list.txt
for name in barn mrpb ros_maps; do
    grep -E "^│ $name +│.*installed \(hinav-benchmarks $VERSION\)" list.txt \
        || { cat list.txt; fail "hinav list: $name not installed from hinav-benchmarks"; }
done

step "hinav run (the default scenario)"
"$HINAV" run --out out/run
"$WORK/venv/bin/python" - out/run/metrics.json "$VERSION" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
assert m["hinav_version"] == sys.argv[2], m["hinav_version"]
PY

step "hinav bench barn --worlds 0"
"$HINAV" bench barn --worlds 0 --jobs 2 --out out/barn --no-progress
step "hinav bench mrpb --worlds maze"
"$HINAV" bench mrpb --worlds maze --jobs 2 --out out/mrpb --no-progress
"$WORK/venv/bin/python" - out/barn/results.sqlite out/mrpb/results.sqlite "$VERSION" <<'PY'
import sqlite3, sys
for store in sys.argv[1:3]:
    rows = sqlite3.connect(store).execute("SELECT DISTINCT hinav_version FROM trials").fetchall()
    assert rows == [(sys.argv[3],)], (store, rows)
PY

step "hinav validate on bundled maps"
DATA_DIR=$("$WORK/venv/bin/python" -c 'import hinav_benchmarks; print(hinav_benchmarks.DATA_DIR)')
case "$DATA_DIR" in "$WORK/venv/"*) ;; *) fail "hinav_benchmarks imported from $DATA_DIR" ;; esac
"$HINAV" validate "$DATA_DIR/ros_maps/nav2/warehouse.yaml"
"$HINAV" validate "$DATA_DIR/mrpb/map10cm/maze/map.yaml"
"$HINAV" validate "$("$WORK/venv/bin/python" -c 'import hinav.data, pathlib
print(pathlib.Path(hinav.data.__file__).parent / "maps" / "depot.yaml")')"
"$HINAV" validate aisle

step "a missing dataset is exit 2 naming the extra"
"$WORK/venv/bin/python" -m pip uninstall --quiet --yes hinav-benchmarks
set +e
"$HINAV" bench barn --worlds 0 --out out/missing 2> missing.txt
code=$?
set -e
[ "$code" = 2 ] || fail "bench barn without the data: exit $code, not 2"
grep -q "pip install 'hinav\[benchmarks\]'" missing.txt || fail "no install hint: $(cat missing.txt)"
cat missing.txt

echo "wheel-check: passed in ${SECONDS} s (hinav $VERSION: build, twine check, fresh-venv install, smoke tests)"
