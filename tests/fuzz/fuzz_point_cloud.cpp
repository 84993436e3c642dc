// libFuzzer harness for one point-cloud reader (built once per format: MUONS_FUZZ_FORMAT and
// MUONS_FUZZ_EXT). Every input must load, or be refused with InputError: anything else (a
// crash, another exception, a leak, a hang, unbounded memory) is a finding. Clouds that load
// are built into a map too, which runs the degenerate-map checks on whatever the reader let in.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

#include "muons/error.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/terrain_map.hpp"

namespace {

// The readers take a path: each input goes to one scratch file, in memory where possible.
const std::string& scratch() {
  static const std::string path = [] {
    const std::string dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return dir + "/muons-fuzz-" + std::to_string(getpid()) + "." MUONS_FUZZ_EXT;
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::FILE* f = std::fopen(scratch().c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data, 1, size, f);
  std::fclose(f);
  muons::LoadOptions options;
  options.format = muons::CloudFormat::MUONS_FUZZ_FORMAT;
  // The last byte picks the options, so both policies (and LAS's ground filter) are reached.
  const uint8_t pick = size ? data[size - 1] : 0;
  options.non_finite = pick & 1 ? muons::NonFinitePolicy::Remove : muons::NonFinitePolicy::Reject;
  options.ground_only = options.format == muons::CloudFormat::Las && (pick & 2);
  try {
    muons::LoadedCloud cloud = muons::load_point_cloud(scratch(), options);
    if (cloud.points.size() <= 20000) muons::TerrainMap::build(std::move(cloud.points), {}, cloud.origin);
  } catch (const muons::InputError&) {
    // A clear refusal is the expected answer to most inputs.
  }
  return 0;
}
