// Phase 4, anytime refinement (not the paper's): when the request's time budget outlasts the
// three phases, the path is shortened until the budget ends or nothing shorter is found.
// Two moves (three with a terrain cost); every new edge is checked like any other, in the
// direction it is driven:
//  - shortcuts: two random points along the path (partial shortcuts, Hauser and
//    Ng-Thow-Hing 2010), or two of its corners, joined straight when that is shorter and
//    passes. They pull the path taut along its route;
//  - informed restarts: a Bi-RRT with long steps that samples only the ellipse in which any
//    shorter path must lie (Gammell et al. 2014), its path then shortened the same way. It
//    replaces the best path when shorter: restarts find other routes (round the other side);
//  - with a terrain cost only, nudges: a corner, or a new one, moved sideways, so the path can
//    leave costly ground it crosses straight (a shortcut only pulls it taut).
// A path is kept as its corners and returned with points every lto_segment m on the surface
// between them (as LTO's output), so a long straight edge over a bump costs what driving it
// does, not its chord. A change is taken when it shortens the path along the surface sampled
// every edge_spacing m (what the vehicle drives over) without lengthening the path returned.
// With a turn cost (w_turn m/rad > 0) a change is taken when it lowers that surface length
// plus w_turn times the heading changes at the corners, whatever it does to the length: a
// pure-pursuit tracker cuts every corner and the drives of the paper-scale study failed
// twice as often near one (docs/SIMULATION.md). With a terrain cost (w_terrain > 0) each
// edge's surface length is weighted by 1 + w_terrain x the mean TA cost of its samples, as
// LTO weighs its segments: shortening alone pulls a path taut against what TA just passes.
// Every random choice comes from the plan's generator and nothing but when to stop depends
// on the clock: a larger budget runs the same iterations further and never returns a longer
// (costlier) path.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>

#include "phases.hpp"

namespace muons {
namespace {

constexpr double kMinGain = 1e-4;        // m: a shortcut must save at least this much
constexpr double kSnap = 0.05;           // m: a shortcut end this close to a corner is the corner
constexpr int kRestartsToConverge = 40;  // restarts in a row that find nothing shorter: done
constexpr int kRestartIterations = 2000;
constexpr double kNudgeShare = 1.0 / 3;  // with a terrain cost: the share of attempts that nudge
constexpr double kNudgeMin = 0.25, kNudgeMax = 8;  // a nudge's reach, in vehicle lengths

// Measures of a path between corners: the length of the path returned (points every
// lto_segment m), its length along the surface sampled every edge_spacing m, and that
// surface length weighted by the terrain cost (the surface length itself without one).
struct Length {
  double returned = 0, surface = 0, cost = 0;
  Length operator+(const Length& o) const { return {returned + o.returned, surface + o.surface, cost + o.cost}; }
  Length operator-(const Length& o) const { return {returned - o.returned, surface - o.surface, cost - o.cost}; }
};

// The heading change (rad, in the xy plane) at corner k of `p`; 0 at its ends.
double turn_at(const Path3& p, std::size_t k) {
  if (k == 0 || k + 1 >= p.size()) return 0;
  const Eigen::Vector2d u = (p[k] - p[k - 1]).head<2>(), v = (p[k + 1] - p[k]).head<2>();
  if (u.squaredNorm() < 1e-18 || v.squaredNorm() < 1e-18) return 0;
  return std::atan2(std::abs(u.x() * v.y() - u.y() * v.x()), u.dot(v));
}
// The heading changes at corners from..to - 1 of `p`.
double turning(const Path3& p, std::size_t from, std::size_t to) {
  double t = 0;
  for (std::size_t k = from; k < std::min(to, p.size()); ++k) t += turn_at(p, k);
  return t;
}

// Corners and the length of each segment between them.
struct Route {
  Path3 corners;
  std::vector<Length> seg;
  Length length() const {
    Length l;
    for (const Length& s : seg) l = l + s;
    return l;
  }
};

class Shortener {
 public:
  explicit Shortener(const PhaseContext& ctx)
      : ctx_(ctx), w_turn_(ctx.request.options.w_turn), w_terrain_(ctx.request.options.w_terrain) {}

  // Without a turn or terrain cost a route is better when shorter along the surface and not
  // longer as returned; with one, when cheaper, whatever its length.
  bool costed() const { return w_turn_ > 0 || terrain(); }
  bool terrain() const { return w_terrain_ > 0; }
  double cost(const Route& r) const { return r.length().cost + w_turn_ * turning(r.corners, 1, r.corners.size()); }
  bool better(const Route& n, const Route& o) const {
    return costed() ? cost(n) < cost(o) - kMinGain : shorter(n.length(), o.length());
  }
  // No route better than `o` is longer than this in the xy plane.
  double bound(const Route& o) const { return costed() ? cost(o) : o.length().returned; }

  // The edge a -> b as it will be returned: its points every lto_segment m, and its length.
  struct Edge {
    Path3 pieces;
    Length length;
  };
  // Its cost is its surface length until drivable() has assessed it: a lower bound of the
  // cost with a terrain cost, the cost itself without one.
  Edge measure(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const {
    Edge e{densify(ctx_, {a, b}, ctx_.request.options.lto_segment), {}};
    e.length = {path_length(e.pieces), path_length(densify(ctx_, e.pieces, ctx_.request.options.edge_spacing)), 0};
    e.length.cost = e.length.surface;
    return e;
  }
  // Each piece passes the edge check, as first_invalid_segment will check it: the pieces'
  // samples are not the long edge's, so near an obstacle one can fail where the other passed.
  // With a terrain cost, a drivable edge's cost is set from its pieces' TA costs.
  bool drivable(Edge& e) const {
    double weighted = 0, length = 0;
    for (std::size_t k = 0; k + 1 < e.pieces.size(); ++k) {
      double ta_cost = 0;
      if (!ctx_.edge_ok(e.pieces[k], e.pieces[k + 1], terrain() ? &ta_cost : nullptr)) return false;
      const double piece = (e.pieces[k + 1] - e.pieces[k]).head<2>().norm();
      weighted += ta_cost * piece;
      length += piece;
    }
    if (terrain()) e.length.cost = e.length.surface * (1 + w_terrain_ * (length > 0 ? weighted / length : 0.0));
    return true;
  }
  // The route through `corners`, or nullopt when `check` and one of its edges is not
  // drivable as returned. Unchecked edges (LTO's, already checked) are still assessed for
  // their terrain cost; one that fails costs as if at every limit.
  std::optional<Route> route(const Path3& corners, bool check) const {
    Route r{corners, {}};
    for (std::size_t i = 0; i + 1 < corners.size(); ++i) {
      Edge e = measure(corners[i], corners[i + 1]);
      if ((check || terrain()) && !drivable(e)) {
        if (check) return std::nullopt;
        e.length.cost = e.length.surface * (1 + w_terrain_);
      }
      r.seg.push_back(e.length);
    }
    return r;
  }

  // Shortcut attempts until `stall` in a row find nothing, `gains` shortcuts were taken or
  // the stop condition says stop. Adds the attempts to `attempts`; true when it stalled.
  bool shorten(Route& r, int stall, int gains, int& attempts) const {
    for (int fails = 0; !ctx_.stop.should_stop(); ++attempts) {
      // One corner (start and goal the same place) has no edge to shorten or nudge.
      if (fails >= stall || r.corners.size() < 2 || (r.corners.size() <= 2 && !terrain())) return true;
      if (!attempt(r)) {
        ++fails;
      } else if (--gains == 0) {
        ++attempts;
        return false;
      } else {
        fails = 0;
      }
    }
    return false;
  }

 private:
  const PhaseContext& ctx_;
  const double w_turn_, w_terrain_;

  static bool shorter(const Length& n, const Length& o) {
    return n.surface < o.surface - kMinGain && n.returned <= o.returned + 1e-9;
  }
  // Applies `splice_into` to r when that makes r better and the change is drivable: the
  // change turns `old`, a stretch of r, into `n()` (all that is compared without a cost).
  template <typename NewLength, typename Splice>
  bool take(Route& r, NewLength&& n, const Length& old, Splice&& splice_into,
            const std::function<bool()>& drivable_change) const {
    if (!costed()) {
      if (!shorter(n(), old) || !drivable_change()) return false;
      splice_into(r);
      return true;
    }
    // A cost compares whole routes: the turns at the corners next to the change change too.
    // A terrain cost is known once the new edges are assessed: first the bound their surface
    // lengths give, then the assessment, then the cost.
    Route candidate = r;
    splice_into(candidate);
    if (!(cost(candidate) < cost(r) - kMinGain)) return false;
    if (terrain()) {
      if (!drivable_change()) return false;
      candidate = r;
      splice_into(candidate);
      if (!(cost(candidate) < cost(r) - kMinGain)) return false;
    } else if (!drivable_change()) {
      return false;
    }
    r = std::move(candidate);
    return true;
  }

  // Corners 0..i stay, then each of `mid` (a corner and the length of the edge into it),
  // then corners j + 1 onwards, the edge into j + 1 being `last` long. A corner equal to the
  // one before it (an edge of no length) is not repeated.
  void splice(Route& r, std::size_t i, std::size_t j, const std::vector<std::pair<Eigen::Vector3d, Length>>& mid,
              const Length& last) const {
    const Path3& p = r.corners;
    Path3 corners(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(i) + 1);
    std::vector<Length> seg(r.seg.begin(), r.seg.begin() + static_cast<std::ptrdiff_t>(i));
    const auto append = [&](const Eigen::Vector3d& v, const Length& into) {
      if (v == corners.back()) return;
      seg.push_back(into);
      corners.push_back(v);
    };
    for (const auto& [v, into] : mid) append(v, into);
    append(p[j + 1], last);
    for (std::size_t k = j + 2; k < p.size(); ++k) {
      seg.push_back(r.seg[k - 1]);
      corners.push_back(p[k]);
    }
    r.corners = std::move(corners);
    r.seg = std::move(seg);
  }

  // A corner, or a new one at a random point of the path, moved sideways by a quarter to
  // eight vehicle lengths (with a terrain cost only): shortcuts only pull a path taut and
  // cannot move it off costly ground it crosses straight; LTO's sideways moves end before
  // the refinement.
  bool nudge(Route& r, const std::vector<Length>& cum) const {
    const Path3& p = r.corners;
    const std::size_t m = p.size();
    const bool move_corner = m > 2 && ctx_.rng.uniform() < 0.5;
    std::size_t k;  // the new corner replaces p[k + 1] (move_corner) or goes between p[k] and p[k + 1]
    Eigen::Vector3d at;
    if (move_corner) {
      k = ctx_.rng.index(m - 2);
      at = p[k + 1];
    } else {
      k = ctx_.rng.index(m - 1);
      at = p[k] + ctx_.rng.uniform() * (p[k + 1] - p[k]);
    }
    const std::size_t next = move_corner ? k + 2 : k + 1;
    const Eigen::Vector2d along = (p[next] - p[k]).head<2>();
    if (along.squaredNorm() < 1e-12) return false;
    const Eigen::Vector2d side = Eigen::Vector2d(-along.y(), along.x()).normalized();
    // Log-uniform reach: small steps fit the path to the ground, large ones jump off a
    // plateau of costly ground (rough or steep all across) that no small step leaves.
    const double reach = ctx_.ta.vehicle().length * kNudgeMin * std::pow(kNudgeMax / kNudgeMin, ctx_.rng.uniform());
    const Eigen::Vector2d xy = at.head<2>() + (ctx_.rng.uniform() < 0.5 ? -reach : reach) * side;
    const std::optional<double> z = ctx_.ta.surface_near(xy.x(), xy.y(), at.z());
    if (!z) return false;
    const Eigen::Vector3d v(xy.x(), xy.y(), *z);
    Edge into = measure(p[k], v), out = measure(v, p[next]);
    return take(
        r, [&] { return into.length + out.length; }, cum[next] - cum[k],
        [&](Route& route) { splice(route, k, next - 1, {{v, into.length}}, out.length); },
        [&] { return drivable(into) && drivable(out); });
  }

  // One shortcut attempt; true when the route got shorter (cheaper).
  bool attempt(Route& r) const {
    const Path3& p = r.corners;
    const std::size_t m = p.size();
    std::vector<Length> cum(m);
    for (std::size_t k = 1; k < m; ++k) cum[k] = cum[k - 1] + r.seg[k - 1];
    // The chord is no longer than any path between the same two points: a cheap first test.
    // With a turn cost the change may also save the turns at corners from..to - 1.
    const auto may_improve = [&](double chord, const Length& old, std::size_t from, std::size_t to) {
      if (!costed()) return chord < old.returned + 1e-9;
      return chord < old.cost + w_turn_ * turning(p, from, to) + 1e-9;
    };
    if (terrain() && (m <= 2 || ctx_.rng.uniform() < kNudgeShare)) return nudge(r, cum);
    if (ctx_.rng.uniform() < 0.3) {  // two corners, every corner between them dropped
      const std::size_t i = ctx_.rng.index(m - 2), j = i + 2 + ctx_.rng.index(m - i - 2);
      const Length old = cum[j] - cum[i];
      if (!may_improve((p[j] - p[i]).norm(), old, i, j + 1)) return false;
      Edge e = measure(p[i], p[j]);
      return take(
          r, [&] { return e.length; }, old, [&](Route& into) { splice(into, i, j - 1, {}, e.length); },
          [&] { return drivable(e); });
    }
    // Two points along the path, chosen by distance travelled.
    std::vector<double> at(m);
    for (std::size_t k = 0; k < m; ++k) at[k] = cum[k].returned;
    double s1 = ctx_.rng.uniform() * at.back(), s2 = ctx_.rng.uniform() * at.back();
    if (s1 > s2) std::swap(s1, s2);
    const auto segment = [&](double s) {
      const auto it = std::upper_bound(at.begin(), at.end(), s);
      return std::min<std::size_t>(m - 2, static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - at.begin() - 1)));
    };
    const std::size_t i = segment(s1), j = segment(s2);
    if (i == j) return false;  // one straight segment already
    const auto point = [&](std::size_t k, double s) -> std::optional<Eigen::Vector3d> {
      const double len = at[k + 1] - at[k];
      const double t = len > 0 ? std::clamp((s - at[k]) / len, 0.0, 1.0) : 0.0;
      const Eigen::Vector3d v = p[k] + t * (p[k + 1] - p[k]);
      if ((v - p[k]).head<2>().norm() < kSnap) return p[k];
      if ((v - p[k + 1]).head<2>().norm() < kSnap) return p[k + 1];
      const std::optional<double> z = ctx_.ta.surface_near(v.x(), v.y(), v.z());
      if (!z) return std::nullopt;
      return Eigen::Vector3d(v.x(), v.y(), *z);
    };
    const std::optional<Eigen::Vector3d> a = point(i, s1), b = point(j, s2);
    if (!a || !b) return false;
    const Length old = cum[j + 1] - cum[i];
    if (!may_improve((*a - p[i]).norm() + (*b - *a).norm() + (p[j + 1] - *b).norm(), old, i, j + 2)) return false;
    Edge into_a = measure(p[i], *a), across = measure(*a, *b), out_of_b = measure(*b, p[j + 1]);
    // An end snapped to a corner makes its edge a whole one of the path: its cost is known.
    if (terrain() && *a == p[i + 1]) into_a.length = r.seg[i];
    if (terrain() && *b == p[j]) out_of_b.length = r.seg[j];
    // The long new edge first: it is the one most likely to fail. The others lie along edges
    // of the path, and need no check where they are whole ones.
    const auto drivable_change = [&] {
      if (!drivable(across)) return false;
      if (*a != p[i] && *a != p[i + 1] && !drivable(into_a)) return false;
      if (*b != p[j] && *b != p[j + 1] && !drivable(out_of_b)) return false;
      return true;
    };
    return take(
        r, [&] { return into_a.length + across.length + out_of_b.length; }, old,
        [&](Route& into) { splice(into, i, j, {{*a, into_a.length}, {*b, across.length}}, out_of_b.length); },
        drivable_change);
  }
};

// A uniform sample of the part of the map where a path shorter than c (from `from` to `to`)
// can pass: the ellipse with those foci whose points are at most c from both together.
Eigen::Vector2d informed_sample(const PhaseContext& ctx, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                                double c, double margin) {
  const Bounds& b = ctx.ta.map().bounds();
  const Eigen::Vector2d centre = 0.5 * (from + to), axis = (to - from).normalized();
  const double d = (to - from).norm(), major = 0.5 * c, minor = 0.5 * std::sqrt(std::max(0.0, c * c - d * d));
  Eigen::Vector2d s = centre;
  for (int tries = 0; tries < 64; ++tries) {
    const double r = std::sqrt(ctx.rng.uniform()), th = 2 * M_PI * ctx.rng.uniform();
    const double u = major * r * std::cos(th), v = minor * r * std::sin(th);
    s = centre + u * axis + v * Eigen::Vector2d(-axis.y(), axis.x());
    if (s.x() >= b.min.x() + margin && s.x() <= b.max.x() - margin && s.y() >= b.min.y() + margin &&
        s.y() <= b.max.y() - margin)
      return s;
  }
  return centre;  // the ellipse lies (almost) outside the map: its centre is on the straight line
}

}  // namespace

PhaseOutput run_refine(const PhaseContext& ctx, const Path3& initial, const std::function<void(const Path3&)>& improved) {
  const auto t0 = std::chrono::steady_clock::now();
  const uint64_t ta0 = ctx.ta.evaluations();
  const double segment = ctx.request.options.lto_segment;
  PhaseOutput out;
  out.stats.name = "refine";
  out.stats.ran = true;
  const Shortener shortener(ctx);
  const auto stall = [](const Route& r) { return std::max(60, 3 * static_cast<int>(r.corners.size())); };

  // The phases' path first, reported every few shortcuts so a stream sees it improve. It is
  // already dense: its length as a route is its own.
  Route best = *shortener.route(initial, false);  // LTO's path: every piece already checked
  Route reported = best;
  int iterations = 0;
  for (bool stalled = false; !stalled && !ctx.stop.should_stop();) {
    stalled = shortener.shorten(best, stall(best), 8, iterations);
    if (shortener.better(best, reported)) {
      reported = best;
      improved(densify(ctx, best.corners, segment));
    }
  }

  const Eigen::Vector3d start = initial.front(), goal = initial.back();
  const double margin = 0.5 * std::min(ctx.ta.vehicle().length, ctx.ta.vehicle().width);
  const double straight = (goal - start).norm();
  out.stats.exit = "converged";
  // Restarts must beat the path last reported. A better path is no longer in the xy plane
  // than shortener.bound(reported): the ellipse's size.
  for (int fruitless = 0; fruitless < kRestartsToConverge && shortener.bound(reported) > straight + kMinGain;
       ++fruitless) {
    if (ctx.stop.should_stop()) break;
    const double size = shortener.bound(reported);
    BiRrtSetup setup;
    setup.step = std::max(ctx.request.params.r_exp_birrt, 0.1 * size);
    setup.max_iterations = kRestartIterations;
    setup.sample = [&] { return informed_sample(ctx, start.head<2>(), goal.head<2>(), size, margin); };
    PhaseOutput restart = run_bi_rrt(ctx, start, goal, setup);
    iterations += restart.stats.iterations;
    if (restart.end != PhaseEnd::Done) continue;
    std::optional<Route> candidate = shortener.route(restart.path, true);
    if (!candidate) continue;
    shortener.shorten(*candidate, stall(*candidate), -1, iterations);
    if (shortener.better(*candidate, reported)) {
      best = std::move(*candidate);
      reported = best;
      fruitless = -1;
      improved(densify(ctx, best.corners, segment));
    }
  }
  if (ctx.stop.cancelled()) {
    out.end = PhaseEnd::Stopped;
    out.stats.exit = "stopped";
  } else if (ctx.stop.timed_out()) {
    out.stats.exit = "budget";
  } else if (ctx.stop.exhausted()) {
    out.stats.exit = "work";
  }
  out.path = densify(ctx, best.corners, segment);
  out.stats.iterations = iterations;
  out.stats.vertices = static_cast<int>(out.path.size());
  out.stats.path_length = path_length(out.path);
  out.stats.ta_evaluations = ctx.ta.evaluations() - ta0;
  out.stats.time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace muons
