#!/usr/bin/env bash
# A lidar map and its missions are the same bit for bit whatever the thread count, Embree's
# ISA or libm's FMA kernels: the checksums and mission lists of scans made with 1 and 2
# threads, with Embree held to SSE2 and with glibc's AVX2/FMA code paths off must be equal.
# Usage: map_determinism_test.sh BUILD_DIR
set -uo pipefail
sim="$1/sim/muons-sim"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=(--terrain T2 --terrain-seed 1 --size 30 --distance 12 --missions 4 --separation 3 --cache-dir "$work/cache")
run() {  # run NAME [ENV=VALUE] -- ARGS...: the map's checksum and the missions, into $work/NAME
  local name=$1; shift
  local env=()
  while [ "$1" != -- ]; do env+=("$1"); shift; done
  shift
  rm -f "$work"/cache/*.pcd "$work"/cache/*.checksum "$work"/cache/*missions*  # scan and draw afresh
  env "${env[@]}" "$sim" map "${args[@]}" "$@" >"$work/$name.map" 2>"$work/$name.err" &&
    env "${env[@]}" "$sim" missions "${args[@]}" "$@" >"$work/$name.missions" 2>>"$work/$name.err" ||
    { echo "FAIL: $name: $(cat "$work/$name.err")"; exit 1; }
  grep -q "scanning" "$work/$name.err" || { echo "FAIL: $name did not scan afresh"; exit 1; }
  grep '^checksum ' "$work/$name.map" >"$work/$name.sum"
  echo "$name: $(cat "$work/$name.sum")"
}
run threads1 -- --threads 1
run threads2 -- --threads 2
run sse2 -- --embree-config max_isa=sse2,verbose=1
grep -qE "ISA +: XMM SSE SSE2 *$" "$work/sse2.map" "$work/sse2.err" || { echo "FAIL: Embree did not take max_isa=sse2"; exit 1; }
run nofma GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F -- --threads 2
failed=0
for name in threads2 sse2 nofma; do
  cmp -s "$work/threads1.sum" "$work/$name.sum" || { echo "FAIL: $name's map differs: $(cat "$work/$name.sum") against $(cat "$work/threads1.sum")"; failed=1; }
  cmp -s "$work/threads1.missions" "$work/$name.missions" || { echo "FAIL: $name's missions differ"; diff "$work/threads1.missions" "$work/$name.missions"; failed=1; }
done
[ "$failed" = 0 ] || exit 1
echo "1 passed, 0 failed"
