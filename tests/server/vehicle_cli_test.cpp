// The rover profile, named and nothing else, through the command-line tools a user has:
// muons-plan on a DTM file, and muons-client against a real muons-server holding the DTM and
// the profile. Every path is judged by the generator's truth, as in the library's test.
#include <gtest/gtest.h>
#include <google/protobuf/util/json_util.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>

#include "../support/server_api.hpp"
#include "../support/vehicle_scenarios.hpp"

namespace muons {
namespace {

using namespace test;

// Runs a command line, returns its exit status (stdout and stderr to `log`).
int run(const std::string& command, const std::string& log) {
  const int st = std::system((command + " >" + log + " 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string xy(const PlanEndpoint& e) {
  std::ostringstream s;
  s.precision(17);
  s << e.x << "," << e.y;
  return s.str();
}

// Waypoints of muons-plan's --out JSON ("waypoints": [{"x": .., "y": .., ..., "yaw": ..}, ...]).
std::vector<Pose> plan_json_waypoints(const std::string& json) {
  std::vector<Pose> out;
  const std::size_t at = json.find("\"waypoints\"");
  if (at == std::string::npos) return out;
  static const std::regex pose(
      R"(\{"x": ([-0-9.eE+]+), "y": ([-0-9.eE+]+), "z": ([-0-9.eE+]+), "roll": ([-0-9.eE+]+), "pitch": ([-0-9.eE+]+), "yaw": ([-0-9.eE+]+)\})");
  const std::string rest = json.substr(at);
  for (auto it = std::sregex_iterator(rest.begin(), rest.end(), pose); it != std::sregex_iterator(); ++it) {
    Pose p;
    p.x = std::stod((*it)[1]), p.y = std::stod((*it)[2]), p.z = std::stod((*it)[3]);
    p.roll = std::stod((*it)[4]), p.pitch = std::stod((*it)[5]), p.yaw = std::stod((*it)[6]);
    out.push_back(p);
  }
  return out;
}

// A vehicle named by its profile and nothing else, on a map file, through muons-plan and through
// muons-client: the pairs planned (each path judged by the truth) by each tool.
struct ThroughTheTools {
  int by_plan = 0, by_client = 0;
};
ThroughTheTools plan_through_the_tools(const Scenario& s, const PointList& map_points, const std::string& profile_json,
                                       const std::string& profile_name, int n, double distance, double tolerance,
                                       double hole_margin) {
  TempDir dir;
  const std::string map = dir.file("map.pcd"), profile = dir.file(profile_name + ".json");
  save_point_cloud(map, map_points);
  std::ofstream(profile) << profile_json;
  const VehicleModel v = parse_vehicle_profile(profile_json, profile).vehicle;
  ThroughTheTools out;

  // muons-plan: the map file and the profile file.
  const PlanPair muons_plan = [&](const PlanEndpoint& a, const PlanEndpoint& b, uint64_t seed) -> std::optional<std::vector<Pose>> {
    const std::string plan = dir.file("plan.json");
    const int st = run(std::string(MUONS_PLAN_BIN) + " --map " + map + " --vehicle " + profile + " --start=" + xy(a) +
                           " --goal=" + xy(b) + " --seed " + std::to_string(seed) + " --out " + plan,
                       dir.file("plan.log"));
    std::ifstream in(plan);
    const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (st != 0 || json.find("\"outcome\": \"success\"") == std::string::npos) {
      std::printf("  muons-plan mission %llu: exit %d\n", static_cast<unsigned long long>(seed), st);
      return std::nullopt;
    }
    return plan_json_waypoints(json);
  };
  out.by_plan = plan_and_check(s, v, muons_plan, n, distance, tolerance, hole_margin);

  // muons-client: the map uploaded, the profile stored on the server, then named.
  ServerProcess server(dir.file("data"));
  const std::string client = std::string(MUONS_CLIENT_BIN) + " --server " + server.address();
  EXPECT_EQ(run(client + " upload " + map + " --name site", dir.file("upload.log")), 0);
  EXPECT_EQ(run(client + " put-profile " + profile, dir.file("put.log")), 0);
  const PlanPair muons_client = [&](const PlanEndpoint& a, const PlanEndpoint& b, uint64_t seed) -> std::optional<std::vector<Pose>> {
    const std::string plan = dir.file("client.json");
    const int st = run(client + " plan site --vehicle " + profile_name + " --start=" + xy(a) + " --goal=" + xy(b) +
                           " --seed " + std::to_string(seed) + " --out " + plan,
                       dir.file("client.log"));
    std::ifstream in(plan);
    const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    v1::PlanResponse r;
    google::protobuf::util::JsonParseOptions o;
    o.ignore_unknown_fields = true;
    if (st != 0 || !google::protobuf::util::JsonStringToMessage(json, &r, o).ok() ||
        r.outcome() != v1::PLAN_OUTCOME_SUCCESS) {
      std::printf("  muons-client mission %llu: exit %d\n", static_cast<unsigned long long>(seed), st);
      return std::nullopt;
    }
    std::vector<Pose> path;
    for (const auto& w : r.waypoints()) {
      Pose p;
      p.x = w.x(), p.y = w.y(), p.z = w.z(), p.roll = w.roll(), p.pitch = w.pitch(), p.yaw = w.yaw();
      path.push_back(p);
    }
    return path;
  };
  out.by_client = plan_and_check(s, v, muons_client, n, distance, tolerance, hole_margin);
  return out;
}

class RoverThroughTheTools : public ::testing::TestWithParam<double> {};

TEST_P(RoverThroughTheTools, PlansNinetyPercentOfGentlePairsThroughMuonsPlanAndMuonsClient) {
  const double post = GetParam();
  Scenario s;
  const PointList posts = rover_dtm(s, post);
  const ThroughTheTools r = plan_through_the_tools(s, posts, kRoverProfileJson, "rover", 10, 40, 0.05 + 0.05 * post, 2 * post);
  std::printf("%.1f m posts: %d of 10 gentle pairs planned by muons-plan, %d by muons-client\n", post, r.by_plan,
              r.by_client);
  EXPECT_GE(r.by_plan, 9);
  EXPECT_GE(r.by_client, 9);
}

INSTANTIATE_TEST_SUITE_P(Grids, RoverThroughTheTools, ::testing::Values(0.5, 1.0, 2.0));

TEST(SmallRobotThroughTheTools, PlansNinetyPercentOfGentlePairsOnATerrestrialScanThroughMuonsPlanAndMuonsClient) {
  Scenario s;
  const PointList scan = terrestrial_scan(s);
  const ThroughTheTools r = plan_through_the_tools(s, scan, kSmallRobotProfileJson, "small", 10, 12, 0.08, 2 * 0.1);
  std::printf("terrestrial scan: %d of 10 gentle pairs planned by muons-plan, %d by muons-client\n", r.by_plan, r.by_client);
  EXPECT_GE(r.by_plan, 9);
  EXPECT_GE(r.by_client, 9);
}

}  // namespace
}  // namespace muons
