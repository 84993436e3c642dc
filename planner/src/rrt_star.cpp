// Phase 2: RRT* seeded with the Bi-RRT path. New vertices are sampled within r_near of a
// random tree vertex and placed at most r_exp^rrt* from their nearest vertex; the best
// parent within r_near is chosen and neighbours are rewired on 3D path length. The phase
// ends when the moving average of vertices within r_near of new samples,
// N_avg_i = alpha N_i + (1 - alpha) N_avg_{i-1}, exceeds N_max^avg.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "phases.hpp"
#include "vertex_grid.hpp"

namespace muons {

PhaseOutput run_rrt_star(const PhaseContext& ctx, const Path3& initial) {
  const auto t0 = std::chrono::steady_clock::now();
  const uint64_t ta0 = ctx.ta.evaluations();
  const PlannerParameters& prm = ctx.request.params;
  const double r_near = prm.k * (initial.back() - initial.front()).norm();
  const double r_exp = prm.r_exp_rrtstar;

  std::vector<Eigen::Vector3d> p;
  std::vector<int> parent;
  std::vector<double> cost;
  std::vector<std::vector<int>> children;
  VertexGrid grid(ctx.ta.map().bounds(), std::clamp(r_near / 2, 0.5, 5.0));
  const auto add = [&](const Eigen::Vector3d& v, int par, double c) {
    const int id = static_cast<int>(p.size());
    p.push_back(v);
    parent.push_back(par);
    cost.push_back(c);
    children.emplace_back();
    if (par >= 0) children[par].push_back(id);
    grid.insert(id, v.x(), v.y());
    return id;
  };
  add(initial[0], -1, 0.0);
  for (std::size_t i = 1; i < initial.size(); ++i)
    add(initial[i], static_cast<int>(i) - 1, cost[i - 1] + (initial[i] - initial[i - 1]).norm());
  const int goal = static_cast<int>(initial.size()) - 1;

  // Moves u under new_parent and shifts the cost of u's whole subtree.
  const auto reparent = [&](int u, int new_parent, double new_cost) {
    auto& siblings = children[parent[u]];
    siblings.erase(std::find(siblings.begin(), siblings.end(), u));
    parent[u] = new_parent;
    children[new_parent].push_back(u);
    const double delta = new_cost - cost[u];
    std::vector<int> stack{u};
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      cost[v] += delta;
      stack.insert(stack.end(), children[v].begin(), children[v].end());
    }
  };

  PhaseOutput out;
  out.stats.name = "rrt*";
  out.stats.ran = true;
  out.stats.exit = "iterations";
  double n_avg = 0;
  std::vector<int> near;
  std::vector<std::pair<double, int>> order;
  int it = 0;
  for (; it < ctx.request.options.rrtstar_max_iterations; ++it) {
    if (ctx.stop.should_stop()) {
      out.end = PhaseEnd::Stopped;
      out.stats.exit = "stopped";
      break;
    }
    const Eigen::Vector3d& v = p[ctx.rng.index(p.size())];
    const double rho = r_near * std::sqrt(ctx.rng.uniform()), theta = 2 * M_PI * ctx.rng.uniform();
    const Eigen::Vector2d s(v.x() + rho * std::cos(theta), v.y() + rho * std::sin(theta));
    const int q = grid.nearest(s.x(), s.y());
    const Eigen::Vector2d from = p[q].head<2>();
    const double d = (s - from).norm();
    if (d < 1e-9) continue;
    const Eigen::Vector2d nxy = d <= r_exp ? s : Eigen::Vector2d(from + (s - from) * (r_exp / d));
    auto z = ctx.connect(p[q], nxy, true);
    if (!z) continue;
    const Eigen::Vector3d n(nxy.x(), nxy.y(), *z);

    near.clear();
    grid.within(n.x(), n.y(), r_near, near);
    near.erase(std::remove_if(near.begin(), near.end(), [&](int u) { return (p[u] - n).norm() > r_near; }),
               near.end());
    n_avg = prm.alpha * static_cast<double>(near.size()) + (1 - prm.alpha) * n_avg;

    // Best parent: the cheapest candidate whose edge passes (q's edge already did).
    int best = q;
    double best_cost = cost[q] + (p[q] - n).norm();
    order.clear();
    for (int u : near)
      if (u != q && cost[u] + (p[u] - n).norm() < best_cost) order.emplace_back(cost[u] + (p[u] - n).norm(), u);
    std::sort(order.begin(), order.end());
    for (const auto& [c, u] : order) {
      if (ctx.edge_ok(p[u], n)) {
        best = u;
        best_cost = c;
        break;
      }
    }
    const int id = add(n, best, best_cost);
    // Rewire: neighbours reached more cheaply through the new vertex.
    for (int u : near) {
      if (u == best || u == 0) continue;
      const double via = best_cost + (n - p[u]).norm();
      if (via < cost[u] - 1e-9 && ctx.edge_ok(n, p[u])) reparent(u, id, via);
    }
    if (n_avg > prm.n_max_avg) {
      out.stats.exit = "n_avg";
      ++it;
      break;
    }
  }
  for (int i = goal; i >= 0; i = parent[i]) out.path.push_back(p[i]);
  std::reverse(out.path.begin(), out.path.end());
  out.stats.iterations = it;
  out.stats.vertices = static_cast<int>(p.size());
  out.stats.path_length = path_length(out.path);
  out.stats.ta_evaluations = ctx.ta.evaluations() - ta0;
  out.stats.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace muons
