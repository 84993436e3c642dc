#!/usr/bin/env bash
# The planner as a library others embed: `cmake --install` to a temporary prefix, then
# examples/embed built in its own build tree against the installed package with only
# find_package(muons), and run; and the same source built with pkg-config alone.
# Usage: install_embed_test.sh BUILD_DIR SOURCE_DIR
set -uo pipefail
build=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cmake --install "$build" --prefix "$work/prefix" --component Unspecified >"$work/install.log" 2>&1 ||
  fail "cmake --install: $(tail -5 "$work/install.log")"
[ -f "$work/prefix/include/muons/planner.hpp" ] || fail "no public headers installed"
[ -f "$work/prefix/include/muons/version.hpp" ] || fail "no version header installed"
! [ -e "$work/prefix/include/muons/src" ] || fail "private sources installed"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S "$src/examples/embed" -B "$work/embed" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$work/prefix" \
  "${launcher[@]}" >"$work/configure.log" 2>&1 || fail "configure against the package: $(tail -20 "$work/configure.log")"
cmake --build "$work/embed" >"$work/build.log" 2>&1 || fail "build against the package: $(tail -20 "$work/build.log")"
"$work/embed/embed" >"$work/run.log" 2>&1 || fail "embed: $(cat "$work/run.log")"
grep -q "^muons $(sed -n 's/.*#define MUONS_VERSION "\(.*\)"/\1/p' "$work/prefix/include/muons/version.hpp"): pose (-15, 0, 0): traversable" "$work/run.log" ||
  fail "unexpected output: $(cat "$work/run.log")"
grep -q "^plan: success, " "$work/run.log" || fail "the plan failed: $(cat "$work/run.log")"
echo "find_package: $(cat "$work/run.log" | tr '\n' ' ')"
# pkg-config: the flags alone build and link the example.
pc=$(find "$work/prefix" -name muons.pc | head -1)
[ -n "$pc" ] || fail "no muons.pc installed"
export PKG_CONFIG_PATH=$(dirname "$pc")
flags=$(pkg-config --cflags --libs muons) || fail "pkg-config --cflags --libs muons"
[ "$(pkg-config --modversion muons)" = "$(grep -o '"[0-9.]*"' "$work/prefix/include/muons/version.hpp" | tr -d '"')" ] ||
  fail "pkg-config version differs from the header's"
# shellcheck disable=SC2086
g++ -std=c++17 -O1 "$src/examples/embed/main.cpp" $flags -o "$work/embed-pc" >"$work/pc.log" 2>&1 || fail "g++ with pkg-config flags: $(tail -20 "$work/pc.log")"
"$work/embed-pc" | grep -q "^plan: success, " || fail "the pkg-config build does not plan"
# Every program says the same version.
version=$(pkg-config --modversion muons)
for prog in planner/muons-plan planner/muons-terrain client/muons-client server/muons-server sim/muons-sim; do
  [ -x "$build/$prog" ] || continue
  [ "$("$build/$prog" --version)" = "$(basename "$prog") $version" ] || fail "$prog --version: $("$build/$prog" --version)"
done
echo "1 passed, 0 failed"
