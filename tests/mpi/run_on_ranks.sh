#!/bin/sh
# Issue 18 end to end: `mpiexec -n N sloshsph run` of a wing-tank case (coarse and short) writes
# what the one-process run writes: every history, walls.vtu and the frames byte for byte, and
# the particle series as one .pvtu over one piece per rank per frame that holds the one-process
# .vtu's particles bit for bit (SAME_SERIES compares them; "none" in a build without VTK);
# resolved.json records the ranks; and its settled.h5 continues on another rank count to the
# same outputs.
# Usage: run_on_ranks.sh SLOSHSPH MPIEXEC CASE WORK_DIR RANKS CONTINUE_RANKS DX DURATION SAME_SERIES
set -eu
bin=$1 mpiexec=$2 case=$3 work=$4 ranks=$5 continue_ranks=$6 dx=$7 duration=$8 same_series=$9
rm -rf "$work"
mkdir -p "$work"
set -- --set resolution.dx="$dx" --set phases.0.duration="$duration" \
  --set phases.1.duration="$duration" --set output.vtu.every="$(awk "BEGIN { print $duration / 4 }")" \
  --threads 1
"$bin" run "$case" "$@" --out "$work/one" > "$work/one.log" 2>&1
"$mpiexec" -n "$ranks" "$bin" run "$case" "$@" --out "$work/many" \
  > "$work/many.log" 2>&1
grep -q "\"ranks\": $ranks" "$work/many/resolved.json" || {
  echo "resolved.json does not record $ranks ranks"; exit 1; }
grep -q "$ranks ranks x 1 threads" "$work/many.log" || {
  echo "the start-up line does not name the ranks"; exit 1; }

same_outputs() {  # every output of the one-process run in $1: the same bytes, or data
  compared=0
  for file in "$work"/one/*.csv "$work"/one/walls.vtu "$work"/one/frame_*.png; do
    [ -e "$file" ] || continue
    cmp "$file" "$1/$(basename "$file")" || { echo "$1: $(basename "$file") differs"; exit 1; }
    compared=$((compared + 1))
  done
  if [ -e "$work/one/particles.pvd" ] && [ "$same_series" != none ]; then
    "$same_series" "$work/one" "$1" || { echo "$1: the particle series differs"; exit 1; }
    compared=$((compared + 1))
  fi
  [ "$compared" -ge 4 ] || { echo "only $compared outputs to compare"; exit 1; }
  echo "$1: $compared outputs the same as one process's"
}
same_outputs "$work/many"
if [ -e "$work/one/particles.pvd" ]; then  # the pieces: one per rank, joined by a .pvtu
  grep -q 'file="particles_00000.pvtu"' "$work/many/particles.pvd" || {
    echo "particles.pvd does not name .pvtu files"; exit 1; }
  pieces=$(ls "$work"/many/particles_00000_*.vtu | wc -l)
  [ "$pieces" -eq "$ranks" ] || { echo "$pieces pieces of particles_00000, not $ranks"; exit 1; }
  [ ! -e "$work/many/particles_00000.vtu" ] || { echo "a gathered .vtu was written"; exit 1; }
fi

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
