// The profile husky-paper is the planner before profiles: 20 seed x preset plans, with and
// without paper_mode, give the paths (fingerprints of their waypoints' bits) that the
// no-option request gave before the default became the measured Husky
// (tests/planner/data/paper_fingerprints.txt, written by the commit that made profiles).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "muons/hash.hpp"
#include "muons/planner.hpp"
#include "muons/vehicle_profile.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

std::shared_ptr<const TerrainMap> terrain() {
  static auto map = [] {
    synthetic::RoughTerrainOptions o;
    o.size = 40;
    o.seed = 7;
    o.keep_clear = {{-15, -15}, {15, 15}, {-15, 15}, {15, -15}};
    return TerrainMap::build(synthetic::rough_terrain(o));
  }();
  return map;
}

uint64_t fingerprint(const PlanResult& r) {
  uint64_t h = fnv1a64(plan_outcome_name(r.outcome));
  for (const Pose& p : r.waypoints)
    for (double v : {p.x, p.y, p.z, p.yaw}) h = fnv1a64(&v, sizeof v, h);
  return h;
}

// Key "PS3/seed 3/paper_mode" -> fingerprint, for the 20 presets with seed = its number.
std::map<std::string, uint64_t> plans_with(const VehicleProfile& profile) {
  std::map<std::string, uint64_t> out;
  for (int i = 1; i <= 20; ++i) {
    for (bool paper_mode : {false, true}) {
      PlanRequest r;
      profile.apply_to(r);
      const std::string preset = "PS" + std::to_string(i);
      r.params = *find_parameter_set(preset);
      r.seed = static_cast<uint64_t>(i);
      r.options.check_edges = !paper_mode;
      const bool diagonal = i % 2 == 0;
      r.start = {-15, diagonal ? -15.0 : 15.0};
      r.goal = {15, diagonal ? 15.0 : -15.0};
      out[preset + "/seed " + std::to_string(i) + (paper_mode ? "/paper_mode" : "/edges")] = fingerprint(plan(terrain(), r));
    }
  }
  return out;
}

TEST(PaperProfile, GivesThePathsTheNoOptionRequestGaveBeforeProfiles) {
  const VehicleProfile* paper = find_builtin_profile("husky-paper");
  ASSERT_NE(paper, nullptr);
  const auto got = plans_with(*paper);
  const std::string path = std::string(MUONS_TEST_DATA_DIR) + "/paper_fingerprints.txt";
  if (const char* w = std::getenv("MUONS_WRITE_FINGERPRINTS"); w && std::strcmp(w, "1") == 0) {
    std::ofstream out(path);
    for (const auto& [k, v] : got) out << k << "\t" << v << "\n";
    GTEST_SKIP() << "wrote " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in) << path;
  std::map<std::string, uint64_t> want;
  for (std::string line; std::getline(in, line);) {
    const auto tab = line.find('\t');
    want[line.substr(0, tab)] = std::stoull(line.substr(tab + 1));
  }
  ASSERT_EQ(want.size(), 40u);
  for (const auto& [k, v] : want) EXPECT_EQ(got.at(k), v) << k;
}

}  // namespace
}  // namespace muons
