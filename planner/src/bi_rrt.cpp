// Phase 1: bidirectional RRT from start and goal. Each tree extends towards a random
// surface sample by at most r_exp^bi-rrt; the other tree then greedily extends towards the
// new vertex (RRT-Connect), and the trees join when an edge links them. Not the paper's:
// when the cap ends it without a join, a focus round samples only around the place where
// the trees came nearest each other (PlanOptions::birrt_focus_iterations).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

#include "phases.hpp"
#include "vertex_grid.hpp"

namespace muons {
namespace {

struct Tree {
  bool forward;  // start tree: edges are driven parent -> child; goal tree: child -> parent
  std::vector<Eigen::Vector3d> p;
  std::vector<int> parent;
  VertexGrid grid;
  Tree(bool fwd, const Bounds& b, double cell) : forward(fwd), grid(b, cell) {}
  int add(const Eigen::Vector3d& v, int par) {
    p.push_back(v);
    parent.push_back(par);
    grid.insert(static_cast<int>(p.size()) - 1, v.x(), v.y());
    return static_cast<int>(p.size()) - 1;
  }
  Path3 to_root(int i) const {
    Path3 out;
    for (; i >= 0; i = parent[i]) out.push_back(p[i]);
    return out;
  }
};

// Extends `t` from its vertex nearest to `target` by at most r; -1 when blocked (with
// partial_extensions: when even its drivable beginning is shorter than r / 4).
int extend(const PhaseContext& ctx, Tree& t, const Eigen::Vector2d& target, double r) {
  const int q = t.grid.nearest(target.x(), target.y());
  const Eigen::Vector2d from = t.p[q].head<2>();
  const double d = (target - from).norm();
  if (d < 1e-6) return -1;
  const Eigen::Vector2d n = d <= r ? target : Eigen::Vector2d(from + (target - from) * (r / d));
  if (auto z = ctx.connect(t.p[q], n, t.forward)) return t.add({n.x(), n.y(), *z}, q);
  const PlanOptions& o = ctx.request.options;
  if (!o.partial_extensions || !o.check_edges) return -1;
  auto v = ctx.steer(t.p[q], n, t.forward, std::max(o.edge_spacing, 0.25 * r));
  return v ? t.add(*v, q) : -1;
}

// How near the trees came: each to the other end, and to each other, and where (the smaller
// tree's vertices looked up in the larger one's grid).
SearchFrontier frontier(const Tree& from_start, const Tree& from_goal, const Eigen::Vector3d& start,
                        const Eigen::Vector3d& goal) {
  SearchFrontier f;
  const auto pose = [](const Eigen::Vector3d& p) { return Pose{p.x(), p.y(), p.z(), 0, 0, 0}; };
  const Eigen::Vector3d& g = from_start.p[from_start.grid.nearest(goal.x(), goal.y())];
  const Eigen::Vector3d& s = from_goal.p[from_goal.grid.nearest(start.x(), start.y())];
  f.nearest_to_goal = pose(g);
  f.distance_to_goal = (g - goal).head<2>().norm();
  f.nearest_to_start = pose(s);
  f.distance_to_start = (s - start).head<2>().norm();
  const bool start_smaller = from_start.p.size() <= from_goal.p.size();
  const Tree& small = start_smaller ? from_start : from_goal;
  const Tree& large = start_smaller ? from_goal : from_start;
  f.gap = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : small.p) {
    const Eigen::Vector3d& u = large.p[large.grid.nearest(v.x(), v.y())];
    const double d = (u - v).head<2>().norm();
    if (d >= f.gap) continue;
    f.gap = d;
    f.gap_start = pose(start_smaller ? v : u);
    f.gap_goal = pose(start_smaller ? u : v);
  }
  f.start_tree_vertices = static_cast<int>(from_start.p.size());
  f.goal_tree_vertices = static_cast<int>(from_goal.p.size());
  return f;
}

// The start tree's vertex nearest `goal` in xy within `radius`, on the goal's level: no
// higher or lower than ground at the pitch limit and one step could climb over the distance
// (not a deck above or below). The root excluded: a path has two points. -1: none.
int nearest_on_level(const PhaseContext& ctx, const Tree& from_start, const Eigen::Vector3d& goal, double radius) {
  const TerrainAssessor& ta = ctx.ta;
  int best = -1;
  double best_d = radius;
  for (std::size_t i = 1; i < from_start.p.size(); ++i) {
    const double d = (from_start.p[i] - goal).head<2>().norm();
    if (d > best_d) continue;
    const double climb = ta.cast_height(0, d) - ta.vehicle().patch_band + ta.vehicle().roughness_limit;
    if (std::abs(from_start.p[i].z() - goal.z()) <= climb) best = static_cast<int>(i), best_d = d;
  }
  return best;
}

// Where samples may fall: half a footprint inside the map, so the patch can be complete.
struct SamplingArea {
  double x0, x1, y0, y1;
};
SamplingArea sampling_area(const PhaseContext& ctx) {
  const Bounds& b = ctx.ta.map().bounds();
  const double margin = 0.5 * std::min(ctx.ta.vehicle().length, ctx.ta.vehicle().width);
  return {b.min.x() + margin, b.max.x() - margin, b.min.y() + margin, b.max.y() - margin};
}

// Samples in the square `half_side` m either side of the midpoint of the trees' nearest
// vertices, cut to the sampling area.
std::function<Eigen::Vector2d()> focus_sampler(const PhaseContext& ctx, const SearchFrontier& f, double half_side) {
  const SamplingArea a = sampling_area(ctx);
  const double cx = 0.5 * (f.gap_start.x + f.gap_goal.x), cy = 0.5 * (f.gap_start.y + f.gap_goal.y);
  const double x0 = std::max(cx - half_side, a.x0), x1 = std::min(cx + half_side, a.x1);
  const double y0 = std::max(cy - half_side, a.y0), y1 = std::min(cy + half_side, a.y1);
  return [&ctx, x0, x1, y0, y1] {
    const double x = ctx.rng.uniform(x0, x1);
    return Eigen::Vector2d(x, ctx.rng.uniform(y0, y1));
  };
}

}  // namespace

PhaseOutput run_bi_rrt(const PhaseContext& ctx, const Eigen::Vector3d& start, const Eigen::Vector3d& goal) {
  BiRrtSetup paper;
  paper.step = ctx.request.params.r_exp_birrt;
  paper.max_iterations = ctx.request.options.birrt_cap(ctx.ta.map().bounds(), ctx.ta.vehicle());
  paper.report_frontier = true;  // the plan's own search: a failure is explained (not the refinement's restarts)
  // Within goal_tolerance of the requested goal, wherever a goal that failed TA moved to.
  const double moved = std::hypot(goal.x() - ctx.request.goal.x, goal.y() - ctx.request.goal.y);
  paper.end_near_goal = std::max(0.0, ctx.request.goal_tolerance - moved);
  paper.focus_iterations = ctx.request.options.birrt_focus_iterations;
  paper.focus_half_side = PlanOptions::kFocusHalfSideLengths * ctx.ta.vehicle().length;
  paper.sample = [&ctx, a = sampling_area(ctx)] {  // one expression as before, so the seed's sequence of draws is today's
    return Eigen::Vector2d(ctx.rng.uniform(a.x0, a.x1), ctx.rng.uniform(a.y0, a.y1));
  };
  return run_bi_rrt(ctx, start, goal, paper);
}

PhaseOutput run_bi_rrt(const PhaseContext& ctx, const Eigen::Vector3d& start, const Eigen::Vector3d& goal,
                       const BiRrtSetup& setup) {
  const auto t0 = std::chrono::steady_clock::now();
  const uint64_t ta0 = ctx.ta.evaluations();
  const double r = setup.step;
  const double cell = std::clamp(2.0 * r, 0.5, 5.0);
  Tree trees[2] = {Tree(true, ctx.ta.map().bounds(), cell), Tree(false, ctx.ta.map().bounds(), cell)};
  trees[0].add(start, -1);
  trees[1].add(goal, -1);

  PhaseOutput out;
  out.stats.name = "bi-rrt";
  out.stats.ran = true;
  int cap = setup.max_iterations;
  std::function<Eigen::Vector2d()> sample = setup.sample;
  bool focused = false;
  int it = 0;
  for (;; ++it) {
    if (it >= cap) {
      if (focused || setup.focus_iterations <= 0) break;
      // The trees have not met: look where they came nearest, the passage between them.
      focused = true;
      cap += setup.focus_iterations;
      sample = focus_sampler(ctx, frontier(trees[0], trees[1], start, goal), setup.focus_half_side);
    }
    if (ctx.stop.should_stop()) {
      out.end = PhaseEnd::Stopped;
      out.stats.exit = "stopped";
      break;
    }
    Tree& a = trees[it % 2];
    Tree& other = trees[1 - it % 2];
    const int ia = extend(ctx, a, sample(), r);
    if (ia < 0) continue;
    // Connect: the other tree walks towards the new vertex until it reaches it or is blocked.
    const Eigen::Vector2d target = a.p[ia].head<2>();
    int joined_at = -1;
    for (int steps = 0; steps < 10000 && !ctx.stop.should_stop(); ++steps) {
      const int q = other.grid.nearest(target.x(), target.y());
      const double gap = (other.p[q].head<2>() - target).norm();
      if (gap <= 1e-9) {  // the walk reached the vertex's xy: joined if on its level (that edge is checked)
        if (ctx.ta.same_level(other.p[q].z(), a.p[ia].z())) joined_at = q;
        break;
      }
      if (gap <= r) {
        const bool ok = other.forward ? ctx.edge_ok(other.p[q], a.p[ia]) : ctx.edge_ok(a.p[ia], other.p[q]);
        if (ok) joined_at = q;
        break;
      }
      if (extend(ctx, other, target, r) < 0) break;
    }
    if (joined_at >= 0) {
      Path3 from_a = a.to_root(ia), from_b = other.to_root(joined_at);
      Path3& head = a.forward ? from_a : from_b;  // ends at the start
      Path3& tail = a.forward ? from_b : from_a;  // ends at the goal
      out.path.assign(head.rbegin(), head.rend());
      const bool same = (head.front() - tail.front()).norm() <= 1e-9;
      out.path.insert(out.path.end(), tail.begin() + (same ? 1 : 0), tail.end());
      out.stats.exit = focused ? "focused" : "joined";
      ++it;
      break;
    }
  }
  if (out.path.empty() && setup.report_frontier) out.frontier = frontier(trees[0], trees[1], start, goal);
  if (out.path.empty() && out.end != PhaseEnd::Stopped) {
    // A goal every way into which fails TA (its ring): the start's tree may have come close.
    const int near = setup.end_near_goal > 0 ? nearest_on_level(ctx, trees[0], goal, setup.end_near_goal) : -1;
    if (near >= 0) {
      const Path3 back = trees[0].to_root(near);
      out.path.assign(back.rbegin(), back.rend());
      out.stats.exit = "near_goal";
    } else {
      out.end = PhaseEnd::Failed;
      out.stats.exit = "iterations";
    }
  }
  out.stats.iterations = it;
  out.stats.vertices = static_cast<int>(trees[0].p.size() + trees[1].p.size());
  out.stats.path_length = path_length(out.path);
  out.stats.ta_evaluations = ctx.ta.evaluations() - ta0;
  out.stats.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace muons
