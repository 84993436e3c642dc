#pragma once
// The planner's three phases and what they share. Internal to the planner library.
#include <Eigen/Core>
#include <functional>
#include <map>
#include <optional>
#include <vector>

#include "muons/planner.hpp"
#include "muons/random.hpp"
#include "muons/stop_condition.hpp"
#include "muons/terrain_assessor.hpp"

namespace muons {

using Path3 = std::vector<Eigen::Vector3d>;  // surface points, start to goal

double path_length(const Path3& path);

struct PhaseContext;
// Splits segments longer than `segment` into equal steps, each new point on the surface
// followed from the segment's start (a segment whose surface is lost stays whole).
Path3 densify(const PhaseContext& ctx, const Path3& path, double segment);

// What every phase needs: TA, the request, the stop condition and the seeded generator.
struct PhaseContext {
  const TerrainAssessor& ta;
  const PlanRequest& request;
  const StopCondition& stop;
  Rng& rng;
  // When set, every edge check that fails counts its TA reason here (the search frontier).
  std::map<TaReason, long>* blocked = nullptr;

  // Driving between an existing vertex q and a new xy: forward drives q -> n, otherwise
  // n -> q. Returns n's surface height when the edge (or, in paper mode, n alone) passes.
  std::optional<double> connect(const Eigen::Vector3d& q, const Eigen::Vector2d& n, bool forward) const;
  // When the edge q -> n is blocked: walks from q towards n, following the surface, and
  // returns the sample a vehicle length before the first one failing TA (the edge to it
  // checked in the driven direction), or nullopt when that is closer to q than min_len.
  std::optional<Eigen::Vector3d> steer(const Eigen::Vector3d& q, const Eigen::Vector2d& n, bool forward,
                                       double min_len) const;
  // Driving a -> b with both heights known; when it passes and `ta_cost` is given, the mean
  // TA cost of its samples (TerrainAssessor::ta_cost) goes there.
  bool edge_ok(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double* ta_cost = nullptr) const;
};

enum class PhaseEnd { Done, Stopped, Failed };

struct PhaseOutput {
  Path3 path;
  PhaseStats stats;
  PhaseEnd end = PhaseEnd::Done;
  std::optional<SearchFrontier> frontier;  // Bi-RRT without a path: where its trees stopped
};

// The paper's Bi-RRT: r_exp^bi-rrt steps towards samples drawn uniformly over the map.
PhaseOutput run_bi_rrt(const PhaseContext& ctx, const Eigen::Vector3d& start, const Eigen::Vector3d& goal);
// Bi-RRT with its own step, iteration cap and sampler (the refinement's informed restarts).
struct BiRrtSetup {
  double step = 1;
  int max_iterations = 1000;
  std::function<Eigen::Vector2d()> sample;
  bool report_frontier = false;  // on failure, say where the trees stopped (PhaseOutput::frontier)
  // When the trees never meet: end at the start tree's vertex nearest the goal, on its level,
  // if one lies within this many metres of it in xy (0: fail). Its path, exit "near_goal".
  double end_near_goal = 0;
  // When max_iterations end without the trees meeting: this many more, sampling the square
  // focus_half_side m either side of where the trees came nearest (0: none).
  int focus_iterations = 0;
  double focus_half_side = 0;
};
PhaseOutput run_bi_rrt(const PhaseContext& ctx, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                       const BiRrtSetup& setup);
PhaseOutput run_rrt_star(const PhaseContext& ctx, const Path3& initial);
PhaseOutput run_lto(const PhaseContext& ctx, const Path3& initial);
// Anytime refinement (not the paper's): shortens `initial` until ctx.stop says stop or it
// converges; calls `improved` with each shorter path. See refine.cpp.
PhaseOutput run_refine(const PhaseContext& ctx, const Path3& initial, const std::function<void(const Path3&)>& improved);

}  // namespace muons
