// Embedding the muons planner: load a map (or make one), assess a pose, plan a path.
//   embed [MAP.pcd|.ply|.las|.xyz]     (no map: a 40 m procedural rough terrain)
#include <cstdio>

#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/version.hpp"

int main(int argc, char** argv) {
  try {
    muons::PointList points;
    if (argc > 1) {
      points = muons::load_point_cloud(argv[1]).points;
    } else {
      muons::synthetic::RoughTerrainOptions terrain;
      terrain.size = 40;
      terrain.keep_clear = {{-15, 0}, {15, 0}};  // no rocks on the mission's ends
      points = muons::synthetic::rough_terrain(terrain);
    }
    // Ingest once (normals, roughness, index, Embree scene); the map is immutable and shared.
    const auto map = muons::TerrainMap::build(std::move(points));

    // Terrain assessment of one pose for the Husky (the planner's default vehicle).
    const muons::TerrainAssessor ta(map, muons::VehicleModel{});
    const muons::Assessment a = ta.assess(-15, 0, 0.0);
    std::printf("muons %s: pose (-15, 0, 0): %s, roll %.3f, pitch %.3f rad, roughness %.3f m\n", muons::kVersion,
                muons::ta_reason_name(a.reason), a.pose.roll, a.pose.pitch, a.roughness);

    // Plan with the paper's PS3; the same seed gives the same path.
    muons::PlanRequest request;
    request.start = {-15, 0};
    request.goal = {15, 0};
    request.params = *muons::find_parameter_set("PS3");
    request.seed = 7;
    const muons::PlanResult result = muons::plan(map, request);
    std::printf("plan: %s, %zu waypoints, %.2f m\n", muons::plan_outcome_name(result.outcome), result.waypoints.size(),
                result.path_length);
    return result.outcome == muons::PlanOutcome::Success ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "embed: %s\n", e.what());
    return 2;
  }
}
