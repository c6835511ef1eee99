#!/bin/sh
# Issue 18 end to end: `mpiexec -n N sloshsph run` of a wing-tank case (coarse and short) writes
# what the one-process run writes, byte for byte: every history, the VTU/PVD series and the
# frames; resolved.json records the ranks; and its settled.h5 continues on another rank count
# to the same outputs.
# Usage: run_on_ranks.sh SLOSHSPH MPIEXEC CASE WORK_DIR RANKS CONTINUE_RANKS DX DURATION
set -eu
bin=$1 mpiexec=$2 case=$3 work=$4 ranks=$5 continue_ranks=$6 dx=$7 duration=$8
rm -rf "$work"
mkdir -p "$work"
set -- --set resolution.dx="$dx" --set phases.0.duration="$duration" \
  --set phases.1.duration="$duration" --threads 1
"$bin" run "$case" "$@" --out "$work/one" > "$work/one.log" 2>&1
"$mpiexec" -n "$ranks" "$bin" run "$case" "$@" --out "$work/many" \
  > "$work/many.log" 2>&1
grep -q "\"ranks\": $ranks" "$work/many/resolved.json" || {
  echo "resolved.json does not record $ranks ranks"; exit 1; }
grep -q "$ranks ranks x 1 threads" "$work/many.log" || {
  echo "the start-up line does not name the ranks"; exit 1; }

same_outputs() {  # every output of the one-process run, byte for byte in $1
  compared=0
  for file in "$work"/one/*.csv "$work"/one/*.pvd "$work"/one/*.vtu "$work"/one/frame_*.png; do
    [ -e "$file" ] || continue
    cmp "$file" "$1/$(basename "$file")" || { echo "$1: $(basename "$file") differs"; exit 1; }
    compared=$((compared + 1))
  done
  [ "$compared" -ge 4 ] || { echo "only $compared outputs to compare"; exit 1; }
  echo "$1: $compared outputs the same as one process's"
}
same_outputs "$work/many"

# The settle's checkpoint, written by rank 0 of $ranks, continued on $continue_ranks.
cp -r "$work/many" "$work/continued"
if [ "$continue_ranks" -gt 1 ]; then
  "$mpiexec" -n "$continue_ranks" "$bin" run "$case" "$@" \
    --out "$work/continued" --from "$work/continued/settled.h5" > "$work/continued.log" 2>&1
else
  "$bin" run "$case" "$@" --out "$work/continued" \
    --from "$work/continued/settled.h5" > "$work/continued.log" 2>&1
fi
same_outputs "$work/continued"
