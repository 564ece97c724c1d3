#!/usr/bin/env bash
# Smoke-test a built archive the way an operator's workstation runs it: unpacked into a fresh
# folder, started with a clean environment (no venv, no PYTHONPATH, HOME in the temp folder).
#   packaging/smoke_test.sh dist/hospital-fleet-VERSION-linux-x86_64.tar.gz
# Checks: --version (top level and a subcommand) equals hospital_fleet/_version.py; `simulate
# paper` (the bundled scenario, by name) exits 0 and writes summary.json; `console --smoke-test`
# opens the window offscreen, runs a few sim seconds with a task, closes, exits 0, and its
# database lands in the user's data directory; `experiment --quick` of the bundled paper.yaml
# (by its path inside the unpacked folder) runs worker processes and writes its report and plots;
# nothing is written into the program folder. Takes about 30 s.
set -euo pipefail
[ $# -eq 1 ] || { echo "usage: $0 DIST_TARBALL" >&2; exit 2; }
TARBALL=$(realpath "$1")
cd "$(dirname "$0")/.."
VERSION=$(sed -n 's/^__version__ *= *"\(.*\)"/\1/p' hospital_fleet/_version.py)
started=$(date +%s)

tmp=$(mktemp -d "${TMPDIR:-/tmp}/hospital-fleet-smoke.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/app" "$tmp/home"
tar -C "$tmp/app" -xzf "$TARBALL"
exe=$(find "$tmp/app" -mindepth 2 -maxdepth 2 -type f -name hospital-fleet -perm -u+x | head -1)
[ -n "$exe" ] || { echo "smoke test: no hospital-fleet executable in $TARBALL" >&2; exit 1; }
appdir=$(dirname "$exe")
# The bundled scenario inside the unpacked folder (the CLI takes a path, not a bundled name).
paper=$appdir/_internal/resources/scenarios/paper.yaml
[ -f "$paper" ] || { echo "smoke test: $paper missing" >&2; exit 1; }
find "$appdir" -print | sort > "$tmp/files-before"

run() {  # a clean environment: no venv on the path, HOME in the temp folder, Qt offscreen
  env -i HOME="$tmp/home" PATH=/usr/bin:/bin QT_QPA_PLATFORM=offscreen LANG=C.UTF-8 "$@"
}
fail() { echo "smoke test FAILED: $*" >&2; exit 1; }

echo "== smoke test of $TARBALL (unpacked $(du -sh --apparent-size "$appdir" | cut -f1))"
v=$(run "$exe" --version) || fail "--version exited $?"
[ "$v" = "hospital-fleet $VERSION" ] || fail "--version said '$v', expected 'hospital-fleet $VERSION'"
v=$(run "$exe" simulate --version) || fail "simulate --version exited $?"
[ "$v" = "hospital-fleet $VERSION" ] || fail "simulate --version said '$v'"
echo "ok  --version: $v"

t0=$(date +%s)
# By bundled name: the program finds resources/scenarios/paper.yaml inside its own folder.
(cd "$tmp/home" && run "$exe" simulate paper --out "$tmp/out" --quiet) || fail "simulate paper exited $?"
[ -s "$tmp/out/summary.json" ] || fail "simulate wrote no summary.json"
echo "ok  simulate paper ($(( $(date +%s) - t0 )) s): summary.json $(wc -c < "$tmp/out/summary.json") bytes"

if run "$exe" console --help >/dev/null 2>&1 && run "$exe" console --help | grep -q -- --smoke-test; then
  t0=$(date +%s)
  (cd "$tmp/home" && run "$exe" console --smoke-test) || fail "console --smoke-test exited $?"
  db=$(find "$tmp/home" -name '*.sqlite3' | head -1)
  [ -n "$db" ] || fail "the console wrote no task database under \$HOME"
  echo "ok  console --smoke-test ($(( $(date +%s) - t0 )) s); database ${db#"$tmp/home"/} in the user's data directory"
else
  fail "this build has no 'console --smoke-test'"
fi

# The experiment runs its simulations in spawn-context worker processes (the frozen executable
# started again: multiprocessing.freeze_support in packaging/entry.py) and plots with matplotlib.
t0=$(date +%s)
(cd "$tmp/home" && run "$exe" experiment "$paper" --quick --jobs 2 --out "$tmp/exp" --quiet) \
  || fail "experiment --quick exited $?"
[ -s "$tmp/exp/report.md" ] && ls "$tmp/exp"/*.png >/dev/null 2>&1 || fail "experiment wrote no report.md / plots"
echo "ok  experiment --quick --jobs 2 ($(( $(date +%s) - t0 )) s): report.md and $(ls "$tmp/exp"/*.png | wc -l) plots"

find "$appdir" -print | sort > "$tmp/files-after"
cmp -s "$tmp/files-before" "$tmp/files-after" \
  || fail "the program wrote into its own folder: $(comm -13 "$tmp/files-before" "$tmp/files-after" | head -5)"
echo "ok  nothing written inside the program folder"
echo "== smoke test passed in $(( $(date +%s) - started )) s"
