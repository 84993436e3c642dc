#pragma once
// Analytic maps for the planner tests.
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "muons/synthetic_terrain.hpp"
#include "muons/terrain_map.hpp"

namespace muons::test {

inline std::shared_ptr<const TerrainMap> heightfield_map(double x0, double y0, double x1, double y1,
                                                         const synthetic::Heightfield& h, double spacing = 0.1,
                                                         uint64_t seed = 1) {
  return TerrainMap::build(synthetic::sample_heightfield(x0, y0, x1, y1, spacing, h, seed));
}

// A fresh directory under the system temp dir, removed when the object goes.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "muons-test-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

}  // namespace muons::test
