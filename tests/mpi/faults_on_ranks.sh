#!/bin/sh
# Issue 18: a failure on one rank stops every rank with one clear message.
# - A guard stop (the dam break with Lennard-Jones walls compresses past 10 % at the far wall):
#   exit 3, the offender's message (the one a single process prints) once, summary "blow-up".
# - An output rank 0 cannot write (pressures.csv is a directory): exit 4 with the file named,
#   every rank stopped.
# - An output only the last rank writes (its VTU piece of the first frame is a directory): the
#   same, from that rank, once, naming the last good checkpoint, without VTK's own report.
# Usage: faults_on_ranks.sh SLOSHSPH MPIEXEC CASES_DIR WORK_DIR RANKS
set -u
bin=$1 mpiexec=$2 cases=$3 work=$4 ranks=$5
rm -rf "$work"
mkdir -p "$work"
fail() { echo "$*"; exit 1; }

"$bin" run "$cases/dam_break.json" --set walls.model='"lennard_jones"' --threads 1 \
  --out "$work/one" > "$work/one.log" 2>&1
[ $? -eq 3 ] || fail "one process: expected the guard's stop (exit 3)"
"$mpiexec" -n "$ranks" "$bin" run "$cases/dam_break.json" --set walls.model='"lennard_jones"' \
  --threads 1 --out "$work/many" > "$work/many.log" 2>&1
status=$?
[ "$status" -eq 3 ] || fail "$ranks ranks: exit $status, expected 3"
[ "$(grep -c '^error: blow-up' "$work/many.log")" -eq 1 ] || fail "not one blow-up message"
grep '^error: blow-up' "$work/one.log" > "$work/one.message"
grep '^error: blow-up' "$work/many.log" > "$work/many.message"
cmp "$work/one.message" "$work/many.message" || fail "not the one-process message"
grep -q '"status": "blow-up"' "$work/many/summary.json" || fail "summary.json: no blow-up"

mkdir -p "$work/unwritable/pressures.csv"
timeout 120 "$mpiexec" -n "$ranks" "$bin" run "$cases/study/wingtank_30.json" \
  --set resolution.dx=0.03 --threads 1 --out "$work/unwritable" > "$work/unwritable.log" 2>&1
status=$?
[ "$status" -eq 4 ] || fail "unwritable output: exit $status, expected 4"
grep -q "cannot write .*pressures.csv" "$work/unwritable.log" || fail "the file is not named"
last=$((ranks - 1))
mkdir -p "$work/unwritable_piece/particles_00000_$last.vtu"
timeout 120 "$mpiexec" -n "$ranks" "$bin" run "$cases/study/wingtank_30.json" \
  --set resolution.dx=0.03 --threads 1 --out "$work/unwritable_piece" \
  > "$work/unwritable_piece.log" 2>&1
status=$?
[ "$status" -eq 4 ] || fail "unwritable piece: exit $status, expected 4"
[ "$(grep -c "^error: .*particles_00000_$last.vtu" "$work/unwritable_piece.log")" -eq 1 ] ||
  fail "the piece is not named once"
grep -q "last good checkpoint .*checkpoint.h5" "$work/unwritable_piece.log" ||
  fail "the last rank does not name the last good checkpoint"
[ ! -e "$work/unwritable_piece/particles_00000.pvtu" ] || fail "a summary names a missing piece"
! grep -q "vtkXMLUnstructuredGridWriter\|vtkCompositeDataPipeline" "$work/unwritable_piece.log" ||
  fail "VTK's own error report printed besides the message"
echo "guard stop and output errors on $ranks ranks: one message each, exits 3 and 4"
