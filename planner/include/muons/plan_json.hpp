#pragma once
// JSON rendering of a plan result (for muons-plan --out and scripts), and reading paths back.
#include <string>
#include <utility>
#include <vector>

#include "muons/planner.hpp"

namespace muons {

// s with the characters JSON strings cannot hold as they are escaped (no quotes around it).
std::string json_escape(const std::string& s);

std::string plan_result_json(const PlanResult& result, const PlanRequest& request,
                             const std::string& params_name);

// A path's TA as one JSON object (plan_result_json's "path_terrain"); "hardest" only when a
// sample passed.
std::string path_terrain_json(const PathTerrain& terrain);

// Paths to check (muons-plan --check-paths), each with a name: a plan result as
// plan_result_json writes it ({"waypoints": [{"x", "y", "z"}, ...]}), a bare array of [x, y]
// or [x, y, z], or JSON lines of {"key": ..., "waypoints": [[x, y], ...]} (a campaign's
// paths file, whose failed plans have no waypoints). A waypoint without z has NaN there (the
// top surface). InputError naming the source, the line and the problem otherwise.
struct NamedPath {
  std::string name;
  std::vector<Pose> waypoints;
};
std::vector<NamedPath> read_paths_json(const std::string& text, const std::string& source);

}  // namespace muons
