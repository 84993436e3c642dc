#!/usr/bin/env bash
# Builds muons and runs the whole test suite, then each libFuzzer harness for 20 s
# (MUONS_FUZZ_SECONDS). Installs the Debian packages it needs first (run as root on a fresh
# Debian 12 machine). Compilation is cached with ccache.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${MUONS_BUILD_DIR:-build}
# Cache hits across checkouts in different folders (CI clones afresh each run).
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=true
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" -j2
ctest --test-dir "$build_dir" -j2 --output-on-failure --timeout 600
# The fuzzers, briefly (from the committed corpus, which holds every earlier finding).
bash scripts/fuzz.sh "${MUONS_FUZZ_SECONDS:-20}"
command -v ccache >/dev/null && ccache --show-stats 2>/dev/null | grep -iE "hits|misses" | head -3 || true
