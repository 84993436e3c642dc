#pragma once
// The three-phase MUONS planner: Bi-RRT finds a feasible path, RRT* shortens it, and local
// trajectory optimization (LTO) refines it for length, curvature and traversability. Every
// phase uses terrain assessment (TA); edges are checked too unless the request asks for
// the paper's waypoint-only behaviour.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "muons/geometry.hpp"
#include "muons/parameters.hpp"
#include "muons/terrain_assessor.hpp"
#include "muons/terrain_map.hpp"
#include "muons/vehicle_model.hpp"

namespace muons {

struct PlanEndpoint {
  double x = 0, y = 0;
  std::optional<double> z;    // picks the level of a multi-level map; default: the top surface
  std::optional<double> yaw;  // default: free (start faces its first edge)
};

// Fixed parameters: not among the paper's seven, documented in docs/PLANNER.md.
struct PlanOptions {
  bool check_edges = true;     // false: the paper's behaviour (TA at waypoints only)
  double edge_spacing = 0.25;  // m between TA samples along an edge
  int birrt_max_iterations = 20000;  // NoPath when the trees have not joined by then
  // The largest cap a request over the network or the command line may ask for (minutes of
  // work on a large map); in-process callers may go further and bound the time instead.
  static constexpr int kMaxBirrtIterations = 1000000;
  // The cap above is for a map of up to 100 m x 100 m and a Husky-sized footprint; a map
  // holding more footprints gets proportionally more iterations (at most
  // kMaxBirrtIterations): the trees must cover the map to join across it. Not the paper's
  // (false): see docs/PLANNER.md.
  bool birrt_scale_with_map = false;
  // Bi-RRT's focus (not the paper's: 0, off): when the cap ends the search without the trees
  // meeting, this many more iterations sample only the square kFocusHalfSideLengths vehicle
  // lengths either side of where the trees came nearest each other, the narrow passage Voronoi
  // sampling rarely enters. A plan joined within the cap is unchanged. See docs/PLANNER.md.
  int birrt_focus_iterations = 0;
  static constexpr double kFocusHalfSideLengths = 3;
  // The cap Bi-RRT runs with on a map of these bounds for this vehicle.
  int birrt_cap(const Bounds& map, const VehicleModel& vehicle) const;
  // Bi-RRT keeps the drivable beginning of a blocked extension (up to a vehicle length before
  // its first failing TA sample, if at least a quarter of r_exp^bi-rrt long) instead of
  // discarding it, so trees grow into passages narrower than their step. Not the paper's
  // (false): see docs/PLANNER.md.
  bool partial_extensions = false;
  int rrtstar_max_iterations = 5000;
  int lto_max_iterations = 400;
  double lto_segment = 1.0;    // LTO subdivides longer segments so each has lateral freedom
  double lto_shrink = 0.5;     // an LTO step multiplies one vertex's offset by this
  double w_curvature = 0.5;    // LTO cost: m per rad of heading change
  double w_traversability = 0.5;  // LTO cost: a segment costs length x (1 + w x TA cost of its end),
                                  // TA cost = mean of |roll|, |pitch|, roughness over their limits
  // Planning time (s; 0: none). When the three phases end inside it, the anytime refinement
  // (not the paper's) shortens the path until it ends; when it ends inside a phase, the plan
  // is timed_out with the best path so far. See docs/PLANNER.md.
  double time_budget_s = 0;
  // Refinement time (s; 0: none; not the paper's): after the three phases, however long they
  // took, the anytime refinement runs for at most this long (less when it converges, or the
  // time budget ends first). Unlike a budget it never cuts a phase short.
  double refine_time_s = 0;
  static constexpr double kMaxRefineTimeS = 3600;
  static constexpr double kMaxTimeBudgetS = 86400;  // a day: far beyond any plan, and no clock overflows
  // Refinement work (TA evaluations; 0: none; not the paper's): the refinement stops after
  // this many of its own TA evaluations, less when it converges. A time bound ends at a point
  // that depends on the machine and its load; a work bound gives the same path for the same
  // seed anywhere. With refine_time_s or a time budget, whichever ends first.
  int64_t refine_evaluations = 0;
  static constexpr int64_t kMaxRefineEvaluations = 1000000000;
  // Turn cost of the refinement (m per rad of heading change at its corners; 0: none, it
  // only shortens; not the paper's): a tracker cuts corners, so the refinement trades length
  // for fewer, gentler turns. See docs/PLANNER.md.
  double w_turn = 0;
  static constexpr double kMaxTurnWeight = 100;
  // Terrain cost of the refinement (0: none, it only shortens; not the paper's): a metre of
  // path costs 1 + w_terrain x the mean TA cost of its samples (TerrainAssessor::ta_cost, as
  // LTO weighs it), so the refinement stops pulling paths taut against TA's limits: rough
  // ground just passing, steep climbs, a drop's rim. See docs/PLANNER.md.
  double w_terrain = 0;
  static constexpr double kMaxTerrainWeight = 100;

  void validate() const;
  // InputError naming `field` unless `seconds` is a refinement time in [0, kMaxRefineTimeS]:
  // one check for the options, the service's request and the tools' flags.
  static void validate_refine_time(double seconds, const std::string& field);
  // InputError naming `field` unless `seconds` is a planning time in [0, kMaxTimeBudgetS].
  static void validate_time_budget(double seconds, const std::string& field);
  // InputError naming `field` unless `n` is a focus in [0, kMaxBirrtIterations] iterations.
  static void validate_focus_iterations(int64_t n, const std::string& field);
  // InputError naming `field` unless `n` is a refinement work bound in [0, kMaxRefineEvaluations].
  static void validate_refine_evaluations(int64_t n, const std::string& field);
  // InputError naming `field` unless `w` is a turn cost in [0, kMaxTurnWeight] (m/rad).
  static void validate_turn_weight(double w, const std::string& field);
  // InputError naming `field` unless `w` is a terrain cost in [0, kMaxTerrainWeight].
  static void validate_terrain_weight(double w, const std::string& field);
};

struct PlanRequest {
  PlanEndpoint start, goal;
  PlannerParameters params;
  VehicleModel vehicle;
  PlanOptions options;
  uint64_t seed = 0;
  // Goal fails TA: plan to the nearest passing pose within this many metres (its level); no edge
  // enters it (trees never meet): end at the start tree's vertex nearest it this near. 0: none.
  double goal_tolerance = 0;
  // When the start fails TA (but has a surface): let poses within its footprint pass, unless
  // they tilt more than the start (TerrainAssessor::forgive_footprint).
  bool allow_untraversable_start = false;
  // When the search within `vehicle`'s limits ends NoPath (its iteration cap, not a stop),
  // search once more with these limits (the vehicle without its margin; validated no tighter
  // than `vehicle`'s), in what is left of the time budget. Unset: NoPath stands.
  std::optional<CapabilityLimits> capability;
  // Ground no pose of the path may reach into (keep_out.hpp), in the map file's coordinates;
  // a zone may not hold the start or the goal. Both searches keep out of them.
  std::vector<KeepOutZone> keep_out;
  // What TA checks, in order (in-process callers; null: standard_ta_criteria()). A list with
  // a criterion of the caller's own plans around what it refuses.
  std::shared_ptr<const TaCriteria> criteria;
};

enum class PlanOutcome {
  Success,
  StartOffMap,
  GoalOffMap,
  StartUntraversable,
  GoalUntraversable,
  NoPath,     // an iteration cap was reached before Bi-RRT joined its trees
  TimedOut,
  Cancelled,
};
const char* plan_outcome_name(PlanOutcome outcome);

struct PhaseStats {
  std::string name;  // "bi-rrt", "rrt*", "lto", "refine"
  bool ran = false;
  double time_ms = 0;
  int iterations = 0;
  int vertices = 0;
  double path_length = 0;  // 3D length of the phase's output path (m)
  uint64_t ta_evaluations = 0;
  std::string exit;  // why the phase stopped: "joined", "n_avg", "iterations", "converged",
                     // "budget" (refine: its time ended), "work" (refine: its TA evaluations
                     // ended), "stopped", "near_goal" (bi-rrt: see goal_tolerance),
                     // "focused" (bi-rrt: joined in its focus, see birrt_focus_iterations)
};

// Where a search that found no path stopped (NoPath, or TimedOut/Cancelled during Bi-RRT):
// how near each tree came to the other end, how near the trees came to each other, and the
// TA reasons that blocked their steps, most frequent first.
struct SearchFrontier {
  Pose nearest_to_goal;          // the start tree's vertex nearest the goal (xy)
  double distance_to_goal = 0;   // m, in xy
  Pose nearest_to_start;         // the goal tree's vertex nearest the start
  double distance_to_start = 0;
  double gap = 0;                // m: the least xy distance between a vertex of each tree
  Pose gap_start, gap_goal;      // those two vertices (of the start's tree, of the goal's): where the trees came nearest
  int start_tree_vertices = 0, goal_tree_vertices = 0;
  std::vector<std::pair<std::string, long>> blocked_by;  // TA reason, steps it blocked
};

// TA along a returned path, every edge_spacing m, each sample heading along its edge: how
// near the vehicle's limits the path drives. An edge-checked path passes at every sample; a
// paper_mode path (waypoints checked only) may not: such an edge is summed up to its first
// failing sample, and `failing_edges` counts them.
struct PathTerrain {
  int samples = 0;            // passing samples summed
  int failing_edges = 0;
  double mean_ta_cost = 0;    // TerrainAssessor::ta_cost: 0 level and smooth, ~1 at the limits
  double max_ta_cost = 0;     // above 1 only inside a forgiven start's footprint
  Assessment hardest;         // the sample of max_ta_cost (none when samples is 0)
  // Why the failing edges fail: the TA reason of each one's first failing sample, counted,
  // most frequent first ("hole" where no surface is under a waypoint), and how many of them
  // failed at the vehicle displaced beside the pose (drift margin or slide), not at the pose.
  std::vector<std::pair<std::string, int>> failing_by;
  int failing_beside = 0;
};

struct PlanResult {
  PlanOutcome outcome = PlanOutcome::NoPath;
  std::string message;              // human-readable detail (e.g. the TA reason at the start)
  std::vector<Pose> waypoints;      // start to goal; on TimedOut/Cancelled the best valid path so far, if any
  std::vector<PhaseStats> phases;   // bi-rrt, rrt*, lto
  double path_length = 0;
  double time_ms = 0;
  uint64_t ta_evaluations = 0;
  std::optional<Assessment> start_assessment, goal_assessment;  // the requested endpoints' own TA
  std::optional<Pose> goal_substitute;  // where the path ends when not at the goal (goal_tolerance)
  // The result is the second search's, at PlanRequest::capability: the first, within the
  // vehicle's limits, ended NoPath (the message says so). Phases and frontier are the second's;
  // time and TA evaluations count both.
  bool at_capability = false;
  bool start_forgiven = false;          // the start failed TA and allow_untraversable_start let it pass
  std::optional<SearchFrontier> frontier;  // when Bi-RRT ended without a path
  // When an endpoint fails TA (and no tolerance or forgiveness lets the plan go on): the
  // nearest pose on its level within kNearestPassingRadius that passes, if any.
  std::optional<Pose> nearest_passing;
  static constexpr double kNearestPassingRadius = 3.0;  // m
  // Set whenever waypoints are (not counted in ta_evaluations: assessed after the plan).
  std::optional<PathTerrain> path_terrain;
};

// A phase starting (done = false) or ending (done = true, stats filled in).
struct PlanProgress {
  std::string phase;
  bool done = false;
  PhaseStats stats;
};

// A new current path: what the plan would return if it stopped now. Sent at the end of each
// phase that yields a path and at every improvement the refinement finds.
struct PathImprovement {
  std::string phase;
  double path_length = 0;  // m, as PlanResult::path_length
  double time_ms = 0;      // since planning started
  std::vector<Pose> waypoints;
};

// How a caller steers a running plan: cancellation (a flag, a callback or both), a deadline
// on top of the request's time budget (e.g. the RPC's: it bounds the refinement, which ends a
// little before it, but never starts one), progress events and the path as it improves.
struct PlanControl {
  const std::atomic<bool>* cancel = nullptr;
  std::function<bool()> is_cancelled;
  std::optional<std::chrono::steady_clock::time_point> deadline;
  std::function<void(const PlanProgress&)> on_progress;
  std::function<void(const PathImprovement&)> on_improvement;
};

// Plans on `map`. Request and result are in the map file's coordinates (the map's local
// ones plus TerrainMap::origin). Throws InputError on a bad request (parameters, vehicle, options, a map
// too sparse for the footprint); every planning failure is an outcome in the result.
PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& request, const PlanControl& control);
PlanResult plan(std::shared_ptr<const TerrainMap> map, const PlanRequest& request,
                const std::atomic<bool>* cancel = nullptr);

// PlanResult::path_terrain for any path in the map file's coordinates, as plans return them
// (a stored plan on a newer version of its map, a path drawn by hand): each waypoint on the
// surface near its z (NaN: the top surface), each edge walked from it. A waypoint with no
// surface counts its edges as failing.
PathTerrain assess_path(const TerrainAssessor& ta, const std::vector<Pose>& path, double edge_spacing);

// Checks a path (in the map's local coordinates, as TerrainAssessor) as the planner does: TA at every waypoint (heading of its outgoing edge)
// and the edge check on every segment. Returns the index of the first failing segment or
// waypoint, or -1 when the whole path passes.
int first_invalid_segment(const TerrainAssessor& ta, const std::vector<Pose>& path,
                          double edge_spacing);

}  // namespace muons
