// muons-plan: loads a point-cloud map, plans with MUONS and prints or writes the path.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_args.hpp"
#include "muons/error.hpp"
#include "muons/plan_json.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"

namespace {

const char* kUsage = R"(usage: muons-plan --map FILE --start X,Y[,YAW] --goal X,Y[,YAW] [options]
       muons-plan --map FILE --check-paths PATHS [--vehicle ...] [--edge-spacing M] [--json]
Plans a path across a point-cloud map with the three-phase MUONS planner (Bi-RRT, RRT*, LTO),
or checks given paths on the map for the vehicle: TA along each (how near its limits), and
whether every edge passes.
  --map FILE            point-cloud map (.pcd, .ply, or raw float32 .xyz)
  --format F            pcd, ply, las or xyz (default: from the extension)
  --ground-only         LAS: keep only the points classified ground (class 2)
  --units U             the coordinates' unit when the file declares none or the wrong one:
                        m, ft or us-ft (default: the file's, LAS GeoTIFF keys or WKT; none: metres)
  --keep-outliers       keep stray returns (isolated points off the ground; removed by default)
  --drop-non-finite     remove NaN/inf points (and report them) instead of refusing the map
  --start X,Y[,YAW]     start position (m) and optional heading (rad)
  --goal X,Y[,YAW]      goal position and optional heading
  --start-z Z, --goal-z Z  pick the level of a multi-level map (default: the top surface)
  --goal-tolerance M    when the goal fails TA, plan to the nearest traversable pose within M m
                        on its level (default 0: none)
  --allow-untraversable-start  plan from a start that fails TA, letting its own footprint pass
                        (husky: on)
  --partial-extensions  Bi-RRT keeps the drivable beginning of a blocked extension (not the paper's;
                        husky: on)
  --birrt-iterations N  Bi-RRT's iteration cap before no_path (husky 200000, husky-paper 20000; at most 1000000)
  --birrt-focus N       after the cap, N more iterations sampling where the trees came nearest
                        (husky 20000, husky-paper 0: none; at most 1000000)
  --keep-out X,Y,R      no pose of the path reaches into this disc (m; repeatable; none may hold
                        the start or the goal)
  --birrt-fixed-cap     keep that cap whatever the map's size (husky: it grows with maps holding more
                        footprints than 100 m x 100 m holds Husky footprints)
  --refine-time S       after the three phases, however long they took, refine for at most S s
  --refine-evaluations N  refine for at most N TA evaluations: the same path on any machine
  --w-turn W            the refinement's turn cost: W m per rad of heading change (default 0)
  --w-terrain W         the refinement's terrain cost: a metre costs 1 + W x its TA cost (husky 1, husky-paper 0)
  --params NAME         parameter set: PS1..PS20 or DoPC (default PS3)
  --param-values V      all seven parameters instead: r_exp_birrt,k,r_exp_rrtstar,alpha,n_max_avg,delta_max,delta_min
  --seed N              random seed; the same seed gives the same path (default 0)
  --time-budget S       planning time in seconds, at most 86400 (default: none): the three
                        phases, then the anytime refinement shortens the path until it ends
  --paper-mode          check waypoints only, not the terrain between them (the paper's behaviour)
  --edge-spacing M      TA spacing along edges (default 0.25)
  --out FILE            write the result as JSON
  --json                print the result as JSON on stdout instead of the summary
  --list-presets        print the parameter sets and exit
  --check-paths PATHS   instead of planning: a muons-plan --out result, a JSON array of [x, y(, z)],
                        or JSON lines of {"key": ..., "waypoints": [[x, y], ...]} (a campaign's
                        paths file); one line per path (--json: one JSON object per line)
exit status: 0 success (--check-paths: every path passes), 1 planning failed (see outcome;
--check-paths: a path fails TA), 2 bad input, 3 internal error
)";

void list_presets() {
  std::printf("%-5s %8s %6s %8s %6s %8s %7s %7s\n", "name", "r_bi", "k", "r_rrt*", "alpha", "N_max", "d_max", "d_min");
  for (const auto& s : muons::parameter_sets()) {
    const auto& v = s.values;
    std::printf("%-5s %8.2f %6.3f %8.2f %6.2f %8.2f %7.2f %7.2f\n", s.name.c_str(), v.r_exp_birrt, v.k, v.r_exp_rrtstar,
                v.alpha, v.n_max_avg, v.delta_max, v.delta_min);
  }
}

muons::PlanEndpoint endpoint(const muons::cli::Args& args, const std::string& name) {
  const auto v = muons::cli::parse_list("--" + name, args.require(name), 2, 3);
  muons::PlanEndpoint e;
  e.x = v[0];
  e.y = v[1];
  if (v.size() > 2) e.yaw = v[2];
  if (auto z = args.get(name + "-z")) e.z = muons::cli::parse_double("--" + name + "-z", *z);
  return e;
}

// One line's worth of a path's TA, for the summaries.
std::string terrain_summary(const muons::PathTerrain& t) {
  if (t.samples == 0) return "no sample passes TA";
  char b[200];
  std::snprintf(b, sizeof b, "TA cost mean %.2f, max %.2f at (%.2f, %.2f): roll %.3f, pitch %.3f rad, roughness %.3f m",
                t.mean_ta_cost, t.max_ta_cost, t.hardest.pose.x, t.hardest.pose.y, t.hardest.pose.roll,
                t.hardest.pose.pitch, t.hardest.roughness);
  return b;
}

// "3 edges fail TA (rough 2, roll 1; 1 beside)", or "" when none does.
std::string failing_summary(const muons::PathTerrain& t) {
  if (t.failing_edges == 0) return "";
  std::string s = std::to_string(t.failing_edges) + " edges fail TA (";
  for (std::size_t i = 0; i < t.failing_by.size(); ++i)
    s += (i ? ", " : "") + t.failing_by[i].first + " " + std::to_string(t.failing_by[i].second);
  if (t.failing_beside > 0) s += "; " + std::to_string(t.failing_beside) + " beside";
  return s + ")";
}

// --check-paths: TA along each path on the map; 0 when every edge of every path passes.
int check_paths(const std::shared_ptr<const muons::TerrainMap>& map, const muons::PlanRequest& req,
                const std::string& file, bool json) {
  using namespace muons;
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("--check-paths", "cannot read " + file);
  std::ostringstream text;
  text << in.rdbuf();
  const std::vector<NamedPath> paths = read_paths_json(text.str(), file);
  const TerrainAssessor ta(map, req.vehicle);
  int failing = 0, unchecked = 0;
  for (const NamedPath& p : paths) {
    if (p.waypoints.size() < 2) {  // a campaign's failed plan, or a lone pose: no edge to check
      ++unchecked;
      if (json) std::printf("{\"key\": \"%s\", \"waypoints\": %zu}\n", json_escape(p.name).c_str(), p.waypoints.size());
      else std::printf("%s: %zu waypoints, nothing to check\n", p.name.c_str(), p.waypoints.size());
      continue;
    }
    const PathTerrain t = assess_path(ta, p.waypoints, req.options.edge_spacing);
    if (t.failing_edges > 0) ++failing;
    if (json)  // the plan JSON's path_terrain with the path's name in front
      std::printf("{\"key\": \"%s\", %s\n", json_escape(p.name).c_str(), path_terrain_json(t).substr(1).c_str());
    else
      std::printf("%s: %s, %s\n", p.name.c_str(),
                  t.failing_edges ? failing_summary(t).c_str() : "passes",
                  terrain_summary(t).c_str());
  }
  std::fprintf(stderr, "muons-plan: %zu paths checked, %d fail TA%s\n", paths.size() - unchecked, failing,
               unchecked ? (", " + std::to_string(unchecked) + " with fewer than two waypoints left out").c_str() : "");
  return failing ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace muons;
  try {
    if (cli::print_version_if_asked(argc, argv, "muons-plan")) return 0;
    if (cli::wants_help(argc, argv)) {
      std::cout << kUsage << muons::cli::kVehicleUsage;
      return 0;
    }
    std::set<std::string> value_options{"map", "format", "start", "goal", "start-z", "goal-z", "params", "param-values",
                                        "seed", "time-budget", "edge-spacing", "out", "goal-tolerance",
                                        "birrt-iterations", "birrt-focus", "refine-time", "refine-evaluations", "w-turn", "w-terrain", "units",
                                        "check-paths", "keep-out"};
    value_options.merge(cli::vehicle_options());
    cli::Args args(argc, argv, value_options,
                   {"drop-non-finite", "ground-only", "keep-outliers", "paper-mode", "json", "list-presets", "allow-untraversable-start",
                    "partial-extensions", "birrt-fixed-cap"});
    if (args.flag("list-presets")) {
      list_presets();
      return 0;
    }
    PlanRequest req;
    // The profile's vehicle and planner settings first; every flag below overrides one.
    const VehicleProfile profile = cli::vehicle_profile_arg(args.get("vehicle").value_or(std::string(kDefaultVehicleProfile)));
    profile.apply_to(req);
    for (const cli::VehicleFlag& f : cli::vehicle_flags())
      if (auto v = args.get(f.flag)) {
        req.vehicle.*f.field = cli::parse_double(std::string("--") + f.flag, *v);
        if (req.capability) req.capability->hold(f.field, req.vehicle);  // as the service does
      }
    const std::optional<std::string> check = args.get("check-paths");
    if (check) {
      for (const char* f : {"start", "goal"})
        if (args.get(f)) throw InputError(std::string("--") + f, "--check-paths checks given paths: give no --start or --goal");
    } else {
      req.start = endpoint(args, "start");
      req.goal = endpoint(args, "goal");
    }
    std::string params_name = kDefaultParameterSet;
    if (auto v = args.get("param-values")) {
      if (args.get("params")) throw InputError("--param-values", "give either --params or --param-values, not both");
      const auto p = cli::parse_list("--param-values", *v, 7, 7);
      req.params = {p[0], p[1], p[2], p[3], p[4], p[5], p[6]};
      params_name = "custom";
    } else {
      if (auto n = args.get("params")) params_name = *n;
      auto p = find_parameter_set(params_name);
      if (!p) throw InputError("--params", "unknown parameter set '" + params_name + "' (PS1..PS20 or DoPC)");
      req.params = *p;
    }
    if (auto v = args.get("seed")) req.seed = cli::parse_seed("--seed", *v);
    for (const std::string& z : args.all("keep-out")) {  // plan() checks the zones and names them
      const auto v = cli::parse_list("--keep-out", z, 3, 3);
      req.keep_out.push_back({v[0], v[1], v[2]});
    }
    if (auto v = args.get("time-budget"))
      PlanOptions::validate_time_budget(req.options.time_budget_s = cli::parse_double("--time-budget", *v), "--time-budget");
    if (auto v = args.get("edge-spacing")) req.options.edge_spacing = cli::parse_double("--edge-spacing", *v);
    req.options.check_edges = !args.flag("paper-mode");
    if (auto v = args.get("goal-tolerance")) {
      req.goal_tolerance = cli::parse_double("--goal-tolerance", *v);
      if (req.goal_tolerance < 0) throw InputError("--goal-tolerance", "must be >= 0 (m)");
    }
    if (args.flag("allow-untraversable-start")) req.allow_untraversable_start = true;
    if (args.flag("partial-extensions")) req.options.partial_extensions = true;
    if (auto v = args.get("refine-time")) {
      req.options.refine_time_s = cli::parse_double("--refine-time", *v);
      PlanOptions::validate_refine_time(req.options.refine_time_s, "--refine-time");
    }
    if (auto v = args.get("refine-evaluations"))
      req.options.refine_evaluations =
          cli::parse_int("--refine-evaluations", *v, 0, PlanOptions::kMaxRefineEvaluations);
    if (auto v = args.get("w-turn")) {
      req.options.w_turn = cli::parse_double("--w-turn", *v);
      PlanOptions::validate_turn_weight(req.options.w_turn, "--w-turn");
    }
    if (auto v = args.get("w-terrain")) {
      req.options.w_terrain = cli::parse_double("--w-terrain", *v);
      PlanOptions::validate_terrain_weight(req.options.w_terrain, "--w-terrain");
    }
    if (args.flag("birrt-fixed-cap")) req.options.birrt_scale_with_map = false;
    if (auto v = args.get("birrt-iterations")) req.options.birrt_max_iterations = static_cast<int>(
        cli::parse_int("--birrt-iterations", *v, 1, PlanOptions::kMaxBirrtIterations));
    if (auto v = args.get("birrt-focus")) req.options.birrt_focus_iterations = static_cast<int>(
        cli::parse_int("--birrt-focus", *v, 0, PlanOptions::kMaxBirrtIterations));
    req.params.validate();
    req.options.validate();

    LoadOptions lo;
    if (auto f = args.get("format")) lo.format = parse_cloud_format(*f);
    if (args.flag("drop-non-finite")) lo.non_finite = NonFinitePolicy::Remove;
    lo.ground_only = args.flag("ground-only");
    if (auto u = args.get("units")) lo.units = *u;
    const std::string map_path = args.require("map");
    const auto t0 = std::chrono::steady_clock::now();
    LoadedCloud cloud = load_point_cloud(map_path, lo);
    const double load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (cloud.report.non_finite_removed)
      std::fprintf(stderr, "muons-plan: removed %zu non-finite points from %s\n", cloud.report.non_finite_removed,
                   map_path.c_str());
    if (cloud.report.not_ground_removed)
      std::fprintf(stderr, "muons-plan: left out %zu points not classified ground\n", cloud.report.not_ground_removed);
    std::fprintf(stderr, "muons-plan: loaded %zu points from %s in %.0f ms (units: %s%s%s); building the map...\n",
                 cloud.points.size(), map_path.c_str(), load_ms, cloud.report.units.c_str(),
                 cloud.report.crs.empty() ? "" : "; CRS ", cloud.report.crs.c_str());
    MapOptions mo;
    mo.remove_outliers = !args.flag("keep-outliers");
    auto map = TerrainMap::build(std::move(cloud.points), mo, cloud.origin);
    const MapStats& ms = map->stats();
    if (ms.outliers_removed) std::fprintf(stderr, "muons-plan: removed %zu stray returns\n", ms.outliers_removed);
    std::fprintf(stderr,
                 "muons-plan: map ready in %.0f ms (index %.0f, normals+roughness %.0f, embree %.0f); spacing %.3f m, "
                 "roughness radius %.2f m\n",
                 ms.total_ms, ms.index_ms, ms.normals_ms, ms.embree_ms, ms.spacing, ms.roughness_radius);

    if (check) return check_paths(map, req, *check, args.flag("json"));
    const PlanResult res = plan(map, req);
    const std::string json = plan_result_json(res, req, params_name);
    if (auto out = args.get("out")) {
      std::ofstream f(*out);
      f << json;
      if (!f) throw InputError("--out", "cannot write " + *out);
    }
    if (args.flag("json")) {
      std::cout << json;
    } else {
      const double straight = std::hypot(req.goal.x - req.start.x, req.goal.y - req.start.y);
      std::printf("outcome     %s%s%s\n", plan_outcome_name(res.outcome), res.message.empty() ? "" : ": ",
                  res.message.c_str());
      std::printf("parameters  %s, seed %llu, edges %s\n", params_name.c_str(), static_cast<unsigned long long>(req.seed),
                  req.options.check_edges ? "checked" : "not checked (paper mode)");
      if (res.goal_substitute)
        std::printf("goal        substituted: (%.2f, %.2f, %.2f), %.2f m from the requested goal\n",
                    res.goal_substitute->x, res.goal_substitute->y, res.goal_substitute->z,
                    std::hypot(res.goal_substitute->x - req.goal.x, res.goal_substitute->y - req.goal.y));
      if (res.at_capability) std::printf("vehicle     at its capability: no path within its limits\n");
      if (!res.waypoints.empty())
        std::printf("path        %.2f m over %zu waypoints (straight line %.2f m, excess %.2f m)\n", res.path_length,
                    res.waypoints.size(), straight, res.path_length - straight);
      if (res.path_terrain) {
        const PathTerrain& t = *res.path_terrain;
        std::printf("terrain     %s%s\n", terrain_summary(t).c_str(),
                    t.failing_edges ? (", " + failing_summary(t) + " between waypoints").c_str() : "");
      }
      std::printf("planning    %.1f ms, %llu TA evaluations\n", res.time_ms,
                  static_cast<unsigned long long>(res.ta_evaluations));
      for (const auto& p : res.phases)
        std::printf("  %-7s %8.1f ms %6d iterations %6d vertices %8.2f m  exit: %s\n", p.name.c_str(), p.time_ms,
                    p.iterations, p.vertices, p.path_length, p.exit.c_str());
    }
    return res.outcome == PlanOutcome::Success ? 0 : 1;
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-plan: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-plan: internal error: %s\n", e.what());
    return 3;
  }
}
