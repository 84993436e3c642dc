// muons-bench-ompl: MUONS against OMPL 1.5 on the same terrain, the same missions and the
// same terrain assessment. OMPL plans in SE(2); its StateValidityChecker is our TA and its
// MotionValidator our edge check, so both planners see the same world and their paths meet
// the same constraints. Reports success rate, planning time, path length and excess, TA
// evaluations and time-to-equal-quality both ways, at each of a list of time budgets.
#include <ompl/base/MotionValidator.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/StateValidityChecker.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/SE2StateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/rrt/BiTRRT.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <thread>

#include "report.hpp"
#include "cli_args.hpp"
#include "missions.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/synthetic_terrain.hpp"

namespace {

using namespace muons;
namespace ob = ompl::base;
namespace og = ompl::geometric;
using Clock = std::chrono::steady_clock;
using bench::fmt;
using bench::ms_since;


// The pose of a state on the surface under it.
std::optional<Pose> surface_pose(const TerrainMap& map, const ob::State* s) {
  const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
  auto z = map.surface_z(se2->getX(), se2->getY());
  if (!z) return std::nullopt;
  return Pose{se2->getX(), se2->getY(), *z, 0, 0, se2->getYaw()};
}

class TaValidity : public ob::StateValidityChecker {
 public:
  TaValidity(const ob::SpaceInformationPtr& si, const TerrainAssessor& ta) : ob::StateValidityChecker(si), ta_(ta) {}
  bool isValid(const ob::State* s) const override {
    const auto* se2 = s->as<ob::SE2StateSpace::StateType>();
    return ta_.assess(se2->getX(), se2->getY(), se2->getYaw()).traversable;
  }

 private:
  const TerrainAssessor& ta_;
};

class EdgeMotion : public ob::MotionValidator {
 public:
  EdgeMotion(const ob::SpaceInformationPtr& si, const TerrainAssessor& ta, double spacing)
      : ob::MotionValidator(si), ta_(ta), spacing_(spacing) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    std::pair<ob::State*, double> ignored{nullptr, 0};
    return checkMotion(a, b, ignored);
  }
  bool checkMotion(const ob::State* a, const ob::State* b, std::pair<ob::State*, double>& last) const override {
    const auto pa = surface_pose(ta_.map(), a);
    const auto* sb = b->as<ob::SE2StateSpace::StateType>();
    EdgeCheck e;
    e.ok = false;
    if (pa) e = ta_.check_edge(*pa, sb->getX(), sb->getY(), spacing_);
    if (e.ok) {
      ++valid_;
      return true;
    }
    ++invalid_;
    const double len = pa ? std::hypot(sb->getX() - pa->x, sb->getY() - pa->y) : 0;
    const int n = std::max(1, static_cast<int>(std::ceil(len / spacing_)));
    const double t = std::max(0, e.samples - 2) / static_cast<double>(n);  // the last sample that passed
    if (last.first) si_->getStateSpace()->interpolate(a, b, t, last.first);
    last.second = t;
    return false;
  }

 private:
  const TerrainAssessor& ta_;
  double spacing_;
};

double length3d(const TerrainMap& map, const std::vector<const ob::State*>& states) {
  double len = 0;
  std::optional<Pose> prev;
  for (const ob::State* s : states) {
    auto p = surface_pose(map, s);
    if (p && prev) len += std::sqrt(std::pow(p->x - prev->x, 2) + std::pow(p->y - prev->y, 2) + std::pow(p->z - prev->z, 2));
    if (p) prev = p;
  }
  return len;
}

// Length along the surface: each segment split into equal steps of at most `step` m, every
// point on the surface followed from the segment's start (as the planner densifies), and
// the 3D distances added. The same measure for every planner, whatever its waypoint spacing.
double surface_length(const TerrainAssessor& ta, const std::vector<Pose>& path, double step) {
  double len = 0;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Pose &a = path[i], &b = path[i + 1];
    const double d = std::hypot(b.x - a.x, b.y - a.y);
    const int n = std::max(1, static_cast<int>(std::ceil(d / step)));
    Eigen::Vector3d prev(a.x, a.y, ta.surface_near(a.x, a.y, a.z).value_or(a.z));
    const Eigen::Vector3d end(b.x, b.y, ta.surface_near(b.x, b.y, b.z).value_or(b.z));
    for (int k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / n, x = a.x + t * (b.x - a.x), y = a.y + t * (b.y - a.y);
      std::optional<double> z;
      if (k < n) {
        const double from = ta.cast_height(prev.z(), d / n);
        z = ta.map().caster().surface_below(x, y, from, from - prev.z() + ta.max_drop(d / n));
      }
      const Eigen::Vector3d p = k < n && z ? Eigen::Vector3d(x, y, *z) : (k < n ? Eigen::Vector3d(x, y, prev.z()) : end);
      len += (p - prev).norm();
      prev = p;
    }
  }
  return len;
}

struct Run {
  bool solved = false;
  double pt_ms = NAN;
  double length = NAN;       // along the surface, sampled every metre (the headline measure)
  double fine_length = NAN;  // along the surface, sampled every 0.1 m
  double chord_length = NAN; // straight between the waypoints
  uint64_t ta = 0;
  std::vector<std::pair<double, double>> curve;  // (ms, path length) as the planner improved
};

ob::PlannerPtr make_planner(const std::string& name, const ob::SpaceInformationPtr& si) {
  if (name == "RRTConnect") return std::make_shared<og::RRTConnect>(si);
  if (name == "RRTstar") return std::make_shared<og::RRTstar>(si);
  if (name == "InformedRRTstar") return std::make_shared<og::InformedRRTstar>(si);
  if (name == "BiTRRT") return std::make_shared<og::BiTRRT>(si);
  if (name == "BITstar") return std::make_shared<og::BITstar>(si);
  throw InputError("--planners", "unknown OMPL planner '" + name + "'");
}

Run run_ompl(const std::string& name, const std::shared_ptr<const TerrainMap>& map, const bench::Mission& m,
             double budget_s) {
  Run out;
  const TerrainAssessor ta(map, VehicleModel{});
  auto space = std::make_shared<ob::SE2StateSpace>();
  ob::RealVectorBounds bounds(2);
  const Bounds& b = map->bounds();
  bounds.setLow(0, b.min.x());
  bounds.setHigh(0, b.max.x());
  bounds.setLow(1, b.min.y());
  bounds.setHigh(1, b.max.y());
  space->setBounds(bounds);
  auto si = std::make_shared<ob::SpaceInformation>(space);
  si->setStateValidityChecker(std::make_shared<TaValidity>(si, ta));
  si->setMotionValidator(std::make_shared<EdgeMotion>(si, ta, 0.25));
  si->setup();
  const double yaw = std::atan2(m.gy - m.sy, m.gx - m.sx);
  ob::ScopedState<ob::SE2StateSpace> start(space), goal(space);
  start->setXY(m.sx, m.sy);
  start->setYaw(yaw);
  goal->setXY(m.gx, m.gy);
  goal->setYaw(yaw);
  auto pdef = std::make_shared<ob::ProblemDefinition>(si);
  pdef->setStartAndGoalStates(start, goal, 0.1);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(si));
  const auto t0 = Clock::now();
  pdef->setIntermediateSolutionCallback(
      [&](const ob::Planner*, const std::vector<const ob::State*>& states, const ob::Cost&) {
        // RRT* and Informed RRT* report the states between start and goal only, goal first:
        // put the path in order and add its ends, or its length misses two edges.
        std::vector<Pose> poses;
        for (const ob::State* s : states)
          if (auto p = surface_pose(*map, s)) poses.push_back(*p);
        if (poses.empty()) return;
        const auto d = [](const Pose& p, double x, double y) { return std::hypot(p.x - x, p.y - y); };
        if (d(poses.front(), m.sx, m.sy) > d(poses.back(), m.sx, m.sy)) std::reverse(poses.begin(), poses.end());
        if (d(poses.front(), m.sx, m.sy) > 1e-6) poses.insert(poses.begin(), *surface_pose(*map, start.get()));
        if (d(poses.back(), m.gx, m.gy) > 1e-6) poses.push_back(*surface_pose(*map, goal.get()));
        out.curve.emplace_back(ms_since(t0), surface_length(ta, poses, 1.0));
      });
  ob::PlannerPtr planner = make_planner(name, si);
  planner->setProblemDefinition(pdef);
  planner->setup();
  const ob::PlannerStatus st = planner->solve(ob::timedPlannerTerminationCondition(budget_s));
  if (st == ob::PlannerStatus::EXACT_SOLUTION) {
    auto path = std::static_pointer_cast<og::PathGeometric>(pdef->getSolutionPath());
    og::PathSimplifier(si).simplifyMax(*path);
    std::vector<Pose> poses;
    for (const ob::State* s : path->getStates())
      if (auto p = surface_pose(*map, s)) poses.push_back(*p);
    out.pt_ms = ms_since(t0);
    out.solved = poses.size() == path->getStateCount() && first_invalid_segment(ta, poses, 0.25) < 0;
    std::vector<const ob::State*> states(path->getStates().begin(), path->getStates().end());
    out.chord_length = length3d(*map, states);
    out.length = surface_length(ta, poses, 1.0);
    out.fine_length = surface_length(ta, poses, 0.1);
    out.curve.emplace_back(out.pt_ms, out.length);
  } else {
    out.pt_ms = ms_since(t0);
  }
  out.ta = ta.evaluations();
  return out;
}

Run run_muons(const std::string& preset, const std::shared_ptr<const TerrainMap>& map, const bench::Mission& m,
              uint64_t seed, double budget_s) {
  PlanRequest req;
  req.start = {m.sx, m.sy};
  req.goal = {m.gx, m.gy};
  req.params = *find_parameter_set(preset);
  req.seed = seed;
  req.options.time_budget_s = budget_s;
  Run out;
  PlanControl control;
  const TerrainAssessor ta(map, VehicleModel{});
  control.on_improvement = [&](const PathImprovement& i) {
    out.curve.emplace_back(i.time_ms, surface_length(ta, i.waypoints, 1.0));
  };
  const PlanResult res = plan(map, req, control);
  // Success, or the budget ended inside a phase with a complete path in hand (as an OMPL
  // planner's solution at its budget): either way a path the vehicle can take.
  out.solved = (res.outcome == PlanOutcome::Success || res.outcome == PlanOutcome::TimedOut) &&
               res.waypoints.size() >= 2 && first_invalid_segment(ta, res.waypoints, 0.25) < 0;
  out.pt_ms = res.time_ms;
  if (out.solved) {
    out.length = surface_length(ta, res.waypoints, 1.0);
    out.fine_length = surface_length(ta, res.waypoints, 0.1);
    out.chord_length = res.path_length;
  }
  out.ta = res.ta_evaluations;
  return out;
}

// Earliest time at which the run's path was at most `length` long; NaN if never.
double time_to(const Run& r, double length) {
  for (const auto& [t, l] : r.curve)
    if (l <= length + 1e-9) return t;
  return NAN;
}

// Wilson score interval for a proportion.
std::pair<double, double> wilson(int k, int n) {
  if (n == 0) return {NAN, NAN};
  const double z = 1.96, p = static_cast<double>(k) / n, d = 1 + z * z / n;
  const double c = (p + z * z / (2 * n)) / d, h = z * std::sqrt(p * (1 - p) / n + z * z / (4.0 * n * n)) / d;
  return {c - h, c + h};
}

// Median excess and SR of every planner at every budget, side by side.
std::string budget_table(const std::vector<double>& budgets, const std::vector<std::string>& order,
                         std::map<double, std::map<std::string, std::vector<Run>>>& runs, double distance,
                         double Run::*measure) {
  std::ostringstream md;
  md << "| planner |";
  for (double b : budgets) md << " " << fmt(b * 1000, 0) << " ms |";
  md << "\n|---|";
  for (std::size_t i = 0; i < budgets.size(); ++i) md << "---:|";
  md << "\n";
  for (const auto& name : order) {
    md << "| " << name << " |";
    for (double b : budgets) {
      const auto& rs = runs[b][name];
      std::vector<double> ex;
      for (const Run& r : rs)
        if (r.solved) ex.push_back(r.*measure - distance);
      md << " " << fmt(bench::percentile(ex, 0.5), 2) << " m (" << fmt(static_cast<double>(ex.size()) / rs.size(), 2)
         << ") |";
    }
    md << "\n";
  }
  return md.str();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv, {"size", "missions", "budgets", "budget", "presets", "planners", "seed", "curves"}, {});
    const double size = args.get("size") ? cli::parse_double("--size", *args.get("size")) : 100.0;
    const int n = args.get("missions") ? cli::parse_int("--missions", *args.get("missions")) : 30;
    const uint64_t seed = args.get("seed") ? cli::parse_seed("--seed", *args.get("seed")) : 1;
    const auto split = [](const std::string& s) {
      std::vector<std::string> out;
      std::stringstream ss(s);
      for (std::string v; std::getline(ss, v, ',');) out.push_back(v);
      return out;
    };
    if (args.get("budget") && args.get("budgets")) throw InputError("--budget", "give --budget S or --budgets S1,S2,..., not both");
    std::vector<double> budgets;  // --budget S (one budget, as before) or a list
    for (const auto& b : split(args.get("budget").value_or(args.get("budgets").value_or("0.025,0.05,0.1,0.25,1")))) {
      budgets.push_back(cli::parse_double("--budgets", b));
      if (!(budgets.back() > 0)) throw InputError("--budgets", "every budget must be > 0 s");
    }
    std::sort(budgets.begin(), budgets.end());
    const auto presets = split(args.get("presets").value_or("PS3,PS13,PS18,DoPC"));
    const auto planners = split(args.get("planners").value_or("RRTConnect,RRTstar,InformedRRTstar,BiTRRT,BITstar"));
    for (const auto& p : presets)
      if (!find_parameter_set(p)) throw InputError("--presets", "unknown parameter set '" + p + "'");
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);

    synthetic::RoughTerrainOptions opt;
    opt.size = size;
    opt.seed = seed;
    auto map = TerrainMap::build(synthetic::rough_terrain(opt));
    const TerrainAssessor ta(map, VehicleModel{});
    const double distance = 35.0;
    const auto missions = bench::random_missions(ta, n, distance, seed + 13);

    // runs[budget][planner][mission]
    std::map<double, std::map<std::string, std::vector<Run>>> runs;
    std::vector<std::string> order;
    for (const auto& p : presets) order.push_back("MUONS " + p);
    for (const auto& p : planners) order.push_back("OMPL " + p);
    for (double budget : budgets) {
      ompl::RNG::setSeed(seed);  // every budget sees the same OMPL sequence, as MUONS its seeds
      for (const auto& p : presets)
        for (std::size_t i = 0; i < missions.size(); ++i)
          runs[budget]["MUONS " + p].push_back(run_muons(p, map, missions[i], 1000 + i, budget));
      for (const auto& p : planners)
        for (const auto& m : missions) runs[budget]["OMPL " + p].push_back(run_ompl(p, map, m, budget));
      std::fprintf(stderr, "bench: budget %g s done\n", budget);
    }
    const double top = budgets.back();

    std::ostringstream md;
    md << "Machine: " << bench::cpu_model() << ", " << std::thread::hardware_concurrency() << " hardware threads; "
       << "terrain: procedural rough terrain " << size << " x " << size << " m at 0.1 m, seed " << seed << "; "
       << missions.size() << " random " << distance << " m missions; every planner given the same budget per plan.\n\n"
       << "Median excess over the " << distance << " m straight line (SR in brackets), per time budget; "
       << "lengths along the surface, sampled every metre:\n\n"
       << budget_table(budgets, order, runs, distance, &Run::length)
       << "\nThe same, sampled every 0.1 m:\n\n"
       << budget_table(budgets, order, runs, distance, &Run::fine_length)
       << "\nThe same, measured straight between the waypoints (a long edge over a bump counts its chord):\n\n"
       << budget_table(budgets, order, runs, distance, &Run::chord_length)
       << "\nAt the largest budget (" << fmt(top, 3) << " s):\n\n"
       << "| planner | SR (95 % CI) | median PT | p95 PT | median length | median excess (IQR) | median TA evals |\n"
       << "|---|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& name : order) {
      const auto& rs = runs[top][name];
      std::vector<double> pt, len, ex, tae;
      int ok = 0;
      for (const Run& r : rs) {
        pt.push_back(r.pt_ms);
        tae.push_back(static_cast<double>(r.ta));
        if (!r.solved) continue;
        ++ok;
        len.push_back(r.length);
        ex.push_back(r.length - distance);
      }
      const auto [lo, hi] = wilson(ok, static_cast<int>(rs.size()));
      md << "| " << name << " | " << fmt(static_cast<double>(ok) / rs.size(), 2) << " (" << fmt(lo, 2) << "–" << fmt(hi, 2)
         << ") | " << fmt(bench::percentile(pt, 0.5)) << " ms | " << fmt(bench::percentile(pt, 0.95)) << " ms | "
         << fmt(bench::percentile(len, 0.5), 2) << " m | " << fmt(bench::percentile(ex, 0.5), 2) << " m ("
         << fmt(bench::percentile(ex, 0.75) - bench::percentile(ex, 0.25), 2) << ") | " << fmt(bench::percentile(tae, 0.5), 0)
         << " |\n";
    }
    // Time to equal quality against the first MUONS preset, per mission, both ways.
    const std::string ref = order.front();
    md << "\nTime to equal quality at " << fmt(top, 3) << " s, per mission, against " << ref
       << " (median over the missions where it is reached):\n\n"
       << "| planner | reaches " << ref << "'s length | median time to it | " << ref << " reaches its length | median time for "
       << ref << " |\n|---|---:|---:|---:|---:|\n";
    for (const auto& name : order) {
      if (name == ref) continue;
      std::vector<double> to_ref, ref_to;
      int reached = 0, reverse = 0, both = 0;
      for (std::size_t i = 0; i < missions.size(); ++i) {
        const Run &a = runs[top][name][i], &r = runs[top][ref][i];
        if (!a.solved || !r.solved) continue;
        ++both;
        const double t1 = time_to(a, r.length), t2 = time_to(r, a.length);
        if (std::isfinite(t1)) {
          ++reached;
          to_ref.push_back(t1);
        }
        if (std::isfinite(t2)) {
          ++reverse;
          ref_to.push_back(t2);
        }
      }
      md << "| " << name << " | " << reached << " of " << both << " | " << fmt(bench::percentile(to_ref, 0.5)) << " ms | "
         << reverse << " of " << both << " | " << fmt(bench::percentile(ref_to, 0.5)) << " ms |\n";
    }
    std::fputs(md.str().c_str(), stdout);
    // Excess against budget, one row per (budget, planner, mission), for bench/plot_budgets.py.
    if (auto path = args.get("curves")) {
      std::FILE* f = std::fopen(path->c_str(), "w");
      if (!f) throw InputError("--curves", "cannot write " + *path);
      std::fprintf(f, "budget_s,planner,mission,solved,pt_ms,length_m,fine_length_m,chord_length_m,excess_m\n");
      for (double b : budgets)
        for (const auto& name : order)
          for (std::size_t i = 0; i < runs[b][name].size(); ++i) {
            const Run& r = runs[b][name][i];
            std::fprintf(f, "%g,%s,%zu,%d,%.3f,%.4f,%.4f,%.4f,%.4f\n", b, name.c_str(), i, r.solved ? 1 : 0, r.pt_ms,
                         r.length, r.fine_length, r.chord_length, r.length - distance);
          }
      std::fclose(f);
    }
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-bench-ompl: error: %s\n", e.what());
    return 2;
  }
}
