#!/usr/bin/env bash
# Installs the build into a temporary prefix and runs from there, outside the source tree and
# with no display: --version, a command's --help, a shipped case by name (a short demo with
# frames), and an unknown option. Usage: install_test.sh BUILD_DIR
set -euo pipefail
build="$1"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" > "$work/install.log"
exe="$prefix/bin/sloshsph"
cd "$work"  # no cases/ here: the case must come from the prefix
unset DISPLAY

"$exe" --version | tee "$work/version.txt"
grep -q "^sloshsph [0-9]*\.[0-9]*\.[0-9]* (commit " "$work/version.txt"
# Cases from the prefix, not from the source tree the build came from.
grep -q "shipped cases: $prefix/share/sloshsph/cases$" "$work/version.txt"
"$exe" run --help > "$work/help.txt"
grep -q "sloshsph run CASE" "$work/help.txt"
if "$exe" run demo --no-such-option 2> "$work/bad.txt"; then exit 1; else status=$?; fi
[[ $status == 2 ]] && grep -q -- "--no-such-option" "$work/bad.txt"

"$exe" run demo --threads 1 --out "$work/out" --set resolution.dx=0.05 \
  --set phases.0.duration=0.05 --set phases.1.duration=0.05 \
  --set 'output.frames={"every":0.05,"width":320,"height":120}' --set output.vtu=null \
  --set output.plots=null > "$work/run.log" 2>&1 || { cat "$work/run.log"; exit 1; }
for f in resolved.json summary.json pressures.csv cog.csv frame_00000.png; do
  [[ -s "$work/out/$f" ]] || { echo "missing $f"; ls "$work/out"; exit 1; }
done
grep -q '"commit"' "$work/out/summary.json"
grep -q '"build"' "$work/out/resolved.json"
# The shipped validation cases are found from anywhere.
"$exe" validate --quick --only hydrostatic --threads 1 --out "$work/validate" > "$work/validate.log" 2>&1 ||
  { cat "$work/validate.log"; exit 1; }
echo "install test passed: $prefix"
