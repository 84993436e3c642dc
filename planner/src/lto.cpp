// Phase 3: local trajectory optimization. Every interior vertex gets two lateral
// sub-vertices at +/- delta (delta_max at first) beside it; dynamic programming finds the
// cheapest path through the resulting graph (length + curvature + traversability), which
// becomes the new centre line. Each iteration shrinks the offset of one randomly chosen
// vertex until all offsets reach delta_min or the iteration cap is hit.
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "phases.hpp"

namespace muons {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Layer {
  Eigen::Vector2d lateral{0, 0};
  double heading = 0;
  double delta = 0;
  int size = 1;  // 1 for the fixed start and goal, 3 for interior vertices
  std::array<Eigen::Vector3d, 3> cand;
  std::array<bool, 3> valid{true, false, false};
  std::array<double, 3> trav{0, 0, 0};
};

double heading(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::atan2(b.y() - a.y(), b.x() - a.x()); }

}  // namespace

PhaseOutput run_lto(const PhaseContext& ctx, const Path3& initial) {
  const auto t0 = std::chrono::steady_clock::now();
  const uint64_t ta0 = ctx.ta.evaluations();
  const PlanOptions& opt = ctx.request.options;
  const PlannerParameters& prm = ctx.request.params;

  PhaseOutput out;
  out.stats.name = "lto";
  out.stats.ran = true;
  const Path3 path = densify(ctx, initial, opt.lto_segment);
  const int m = static_cast<int>(path.size());
  std::vector<Layer> layers(m);
  for (int i = 0; i < m; ++i) layers[i].cand[0] = path[i];

  // Places layer i's sub-vertices around its current centre at its current offset.
  const auto place = [&](int i) {
    Layer& L = layers[i];
    const Eigen::Vector3d c = L.cand[0];
    L.trav[0] = ctx.ta.ta_cost(ctx.ta.assess_at(c.x(), c.y(), c.z(), L.heading));
    for (int j = 1; j < 3; ++j) {
      const Eigen::Vector2d xy = c.head<2>() + (j == 1 ? 1.0 : -1.0) * L.delta * L.lateral;
      const double from = ctx.ta.cast_height(c.z(), L.delta);
      auto hit = ctx.ta.map().caster().surface_below(xy.x(), xy.y(), from, from - c.z() + ctx.ta.max_drop(L.delta));
      L.valid[j] = false;
      if (!hit) continue;
      L.cand[j] = {xy.x(), xy.y(), *hit};
      const Assessment a = ctx.ta.assess_at(xy.x(), xy.y(), *hit, L.heading);
      L.valid[j] = a.traversable;
      L.trav[j] = ctx.ta.ta_cost(a);
    }
  };
  for (int i = 1; i + 1 < m; ++i) {
    Layer& L = layers[i];
    L.size = 3;
    L.heading = heading(path[i - 1], path[i + 1]);
    L.lateral = {-std::sin(L.heading), std::cos(L.heading)};
    L.delta = prm.delta_max;
    place(i);
  }

  // edges[i][3 j + k]: driving layer i sub-vertex j -> layer i+1 sub-vertex k (-1 unknown).
  std::vector<std::array<int8_t, 9>> edges(std::max(0, m - 1));
  for (auto& e : edges) e.fill(-1);
  const auto edge = [&](int i, int j, int k) {
    int8_t& e = edges[i][3 * j + k];
    if (e < 0) e = ctx.edge_ok(layers[i].cand[j], layers[i + 1].cand[k]) ? 1 : 0;
    return e == 1;
  };
  const auto forget = [&](int i) {
    if (i > 0) edges[i - 1].fill(-1);
    if (i + 1 < m) edges[i].fill(-1);
  };

  // Cost of arriving at layer i sub-vertex j from k (layer i-1): length weighted by the
  // traversability cost of the vertex reached, plus the turn from h when h >= 0.
  const auto step_cost = [&](int i, int j, int k, int h) {
    const Eigen::Vector3d &b = layers[i].cand[j], &a = layers[i - 1].cand[k];
    double c = (b - a).norm() * (1.0 + opt.w_traversability * layers[i].trav[j]);
    if (h >= 0) c += opt.w_curvature * std::abs(wrap_angle(heading(a, b) - heading(layers[i - 2].cand[h], a)));
    return c;
  };
  // Dynamic programming over (layer, sub-vertex, previous sub-vertex); returns the best
  // choice per layer, or empty when no path passes. Edges are checked lazily: unknown
  // edges are assumed to pass, the winner's edges are then checked, and the search is
  // repeated while one fails. This finds the same path as checking every edge up front.
  std::vector<std::array<double, 9>> f(m);
  std::vector<std::array<int8_t, 9>> back(m);
  const auto usable = [&](int i, int j, int k) { return edges[i][3 * j + k] != 0; };
  const auto search = [&](double& best_cost) -> std::vector<int> {
    for (int i = 1; i < m; ++i) {
      f[i].fill(kInf);
      for (int j = 0; j < layers[i].size; ++j) {
        if (!layers[i].valid[j]) continue;
        for (int k = 0; k < layers[i - 1].size; ++k) {
          if (!layers[i - 1].valid[k] || !usable(i - 1, k, j)) continue;
          double best = kInf;
          int arg = -1;
          if (i == 1) {
            best = 0;
          } else {
            for (int h = 0; h < layers[i - 2].size; ++h) {
              const double prev = f[i - 1][3 * k + h];
              if (prev == kInf) continue;
              const double c = prev + opt.w_curvature * std::abs(wrap_angle(
                                          heading(layers[i - 1].cand[k], layers[i].cand[j]) -
                                          heading(layers[i - 2].cand[h], layers[i - 1].cand[k])));
              if (c < best) {
                best = c;
                arg = h;
              }
            }
          }
          if (best == kInf) continue;
          f[i][3 * j + k] = best + step_cost(i, j, k, -1);
          back[i][3 * j + k] = static_cast<int8_t>(arg);
        }
      }
    }
    best_cost = kInf;
    int bj = 0, bk = -1;
    for (int k = 0; k < layers[m - 2].size; ++k)
      if (f[m - 1][k] < best_cost) {
        best_cost = f[m - 1][k];
        bk = k;
      }
    if (bk < 0) return {};
    std::vector<int> sel(m, 0);
    for (int i = m - 1; i >= 1; --i) {
      sel[i] = bj;
      sel[i - 1] = bk;
      const int h = back[i][3 * bj + bk];
      bj = bk;
      bk = h;
    }
    return sel;
  };
  const auto solve = [&](double& best_cost) -> std::vector<int> {
    for (;;) {
      std::vector<int> sel = search(best_cost);
      if (sel.empty()) return sel;
      bool all_pass = true;
      for (int i = 0; i + 1 < m && all_pass; ++i) all_pass = edge(i, sel[i], sel[i + 1]);
      if (all_pass) return sel;
    }
  };
  // Cost of the current centre line under the same measure.
  const auto centre_cost = [&]() {
    double c = 0;
    for (int i = 1; i < m; ++i) {
      if (!edge(i - 1, 0, 0)) return kInf;
      c += step_cost(i, 0, 0, i >= 2 ? 0 : -1);
    }
    return c;
  };
  // Moves the centre line onto the DP's choice when it is cheaper.
  const auto improve = [&]() {
    double best = kInf;
    const std::vector<int> sel = solve(best);
    if (sel.empty() || !(best < centre_cost() - 1e-9)) return;
    for (int i = 1; i + 1 < m; ++i) {
      if (sel[i] == 0) continue;
      layers[i].cand[0] = layers[i].cand[sel[i]];
      place(i);
      forget(i);
    }
  };

  std::vector<int> active;
  for (int i = 1; i + 1 < m; ++i)
    if (layers[i].delta > prm.delta_min) active.push_back(i);
  out.stats.exit = "converged";
  int it = 0;
  if (m >= 3) {
    improve();
    while (!active.empty()) {
      if (ctx.stop.should_stop()) {
        out.end = PhaseEnd::Stopped;
        out.stats.exit = "stopped";
        break;
      }
      if (it >= opt.lto_max_iterations) {
        out.stats.exit = "iterations";
        break;
      }
      ++it;
      const std::size_t a = ctx.rng.index(active.size());
      const int i = active[a];
      Layer& L = layers[i];
      L.delta = std::max(prm.delta_min, L.delta * opt.lto_shrink);
      if (L.delta <= prm.delta_min) {
        active[a] = active.back();
        active.pop_back();
      }
      place(i);
      forget(i);
      improve();
    }
  }
  for (const Layer& L : layers) out.path.push_back(L.cand[0]);
  out.stats.iterations = it;
  out.stats.vertices = m;
  out.stats.path_length = path_length(out.path);
  out.stats.ta_evaluations = ctx.ta.evaluations() - ta0;
  out.stats.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace muons
