#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang (address and undefined-behaviour sanitizers) and
# runs each for SECONDS (default 20) from the committed seed corpus (tests/fuzz/corpus).
#   scripts/fuzz.sh [SECONDS] [HARNESS ...]     harnesses: pcd ply xyz las requests
# New inputs go to a scratch corpus (MUONS_FUZZ_WORK, default /tmp/muons-fuzz), crashes to
# MUONS_FUZZ_WORK/crashes; the exit status is non-zero when any harness found something.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-20}
shift || true
harnesses=("$@")
[ ${#harnesses[@]} -gt 0 ] || harnesses=(pcd ply xyz las requests)
build_dir=${MUONS_FUZZ_BUILD_DIR:-build-fuzz}
work=${MUONS_FUZZ_WORK:-/tmp/muons-fuzz}
command -v clang++ >/dev/null || { echo "fuzz: clang++ not found (apt-get install clang libclang-rt-14-dev)"; exit 2; }
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMUONS_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build_dir" -j2 --target $(printf 'fuzz_%s ' "${harnesses[@]}")
mkdir -p "$work/crashes"
status=0
for h in "${harnesses[@]}"; do
  mkdir -p "$work/$h"
  log="$work/$h.log"
  echo "fuzz: $h for ${seconds} s"
  # -rss_limit_mb: a reader must not take gigabytes for a small file; -timeout: nor seconds.
  if ! ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1 "$build_dir/tests/fuzz/fuzz_$h" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$work/crashes/$h-" "$work/$h" "tests/fuzz/corpus/$h" >"$log" 2>&1; then
    echo "fuzz: $h FOUND A PROBLEM (log: $log; inputs: $work/crashes/$h-*)"
    grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -5 || true
    status=1
  fi
  grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$log" | sed "s/^/fuzz: $h /" || true
done
exit $status
