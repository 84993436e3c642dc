#!/usr/bin/env bash
# Installs every Debian 12 package muons needs to build and test. Run as root.
# One source of truth: CI, the README commands and the container build all call this.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git openssl
  # planner core
  libeigen3-dev libpcl-dev libembree-dev libtbb-dev libnanoflann-dev libspdlog-dev
  # GeoTIFF DEMs in and TA rasters out; zlib for PNG pictures
  libgdal-dev zlib1g-dev
  # planning service: gRPC, protobuf, reflection/health protos, metrics
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler grpc-proto prometheus-cpp-dev
  # OMPL, the peer in the planner comparison benchmark
  libompl-dev
  # simulation client: DART with the ODE collision detector (ikfast: a missing dependency of libdart-dev)
  libdart-dev libdart-collision-ode-dev libdart-external-ikfast-dev
  # tests and benchmarks; Debian's Python gRPC for the example client and the reflection test
  libgtest-dev libgmock-dev libbenchmark-dev python3-grpcio python3-grpc-tools python3-protobuf
  # pgrep, for the test that a killed campaign takes its workers with it
  procps
  # the campaign report
  python3-pandas python3-scipy python3-matplotlib
)
# libFuzzer harnesses (scripts/fuzz.sh, run by scripts/test.sh); the container build skips them.
[ "${MUONS_DEPS_FUZZ:-1}" = 0 ] || packages+=(clang libclang-rt-14-dev)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages (${missing[*]}); run this script as root" >&2
  exit 1
fi

echo "install-deps: installing ${#missing[@]} packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
