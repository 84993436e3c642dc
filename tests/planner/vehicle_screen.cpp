// The train screen behind TA's sparse-map choices (docs/VEHICLES.md, "Vehicles of every size"):
// the rover profile on DTMs of the tests' generator with other terrain seeds and holes, each
// path judged by the generator's truth. Seed 21 is the tests' own terrain: the figure no
// choice looked at. Not a test: a tool that prints the table.
//   muons_vehicle_screen [--seeds FIRST-LAST] [--posts 0.5,1,2] [--pairs 10]
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "../support/vehicle_scenarios.hpp"

using namespace muons;
using namespace muons::test;

int main(int argc, char** argv) {
  int first = 1, last = 12, pairs = 10;
  std::vector<double> posts = {0.5, 1.0, 2.0};
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i], value = i + 1 < argc ? argv[i + 1] : "(missing)";
    if (flag == "--seeds" && std::sscanf(value.c_str(), "%d-%d", &first, &last) == 2 && first <= last) continue;
    if (flag == "--pairs" && (pairs = std::atoi(value.c_str())) > 0) continue;
    if (flag == "--posts") {
      posts.clear();
      std::stringstream in(value);
      for (std::string p; std::getline(in, p, ',');) posts.push_back(std::atof(p.c_str()));
      if (!posts.empty() && posts.front() > 0) continue;
    }
    std::fprintf(stderr, "muons_vehicle_screen: bad %s %s (--seeds FIRST-LAST, --posts 0.5,1,2, --pairs N)\n",
                 flag.c_str(), value.c_str());
    return 2;
  }
  const VehicleProfile rover = test::rover();
  const auto& result = ::testing::UnitTest::GetInstance()->ad_hoc_test_result();
  std::printf("%-6s", "seed");
  for (double post : posts) std::printf("  %4.1f m posts (violations)", post);
  std::printf("\n");
  std::vector<int> planned(posts.size()), violations(posts.size());
  for (int seed = first; seed <= last; ++seed) {
    std::printf("%-6d", seed);
    for (std::size_t k = 0; k < posts.size(); ++k) {
      Scenario s;
      s.map = TerrainMap::build(rover_dtm(s, posts[k], static_cast<uint64_t>(seed)));
      const int before = result.total_part_count();
      const int n = plan_and_check(s, rover.vehicle, in_process(s.map, rover), pairs, 40, 0.05 + 0.05 * posts[k], 2 * posts[k]);
      const int bad = result.total_part_count() - before;
      planned[k] += n;
      violations[k] += bad;
      std::printf("  %9d / %-3d (%d)          ", n, pairs, bad);
      std::fflush(stdout);
    }
    std::printf("\n");
  }
  std::printf("%-6s", "all");
  for (std::size_t k = 0; k < posts.size(); ++k)
    std::printf("  %9d / %-3d (%d)          ", planned[k], pairs * (last - first + 1), violations[k]);
  std::printf("\n");
  return 0;
}
