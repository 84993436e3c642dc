// muons-bench-ompl: MUONS against OMPL 1.5 on the same terrain, the same missions and the
// same terrain assessment. OMPL plans in SE(2); its StateValidityChecker is our TA and its
// MotionValidator our edge check, so both planners see the same world and their paths meet
// the same constraints. Reports success rate, planning time, path length and excess, TA
// evaluations, and time-to-equal-quality both ways.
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

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <thread>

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
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

std::string fmt(double v, int p = 1) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", p, v);
  return b;
}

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

struct Run {
  bool solved = false;
  double pt_ms = NAN, length = NAN;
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
        out.curve.emplace_back(ms_since(t0), length3d(*map, states));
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
    out.length = length3d(*map, states);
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
  const PlanResult res = plan(map, req);
  Run out;
  out.solved = res.outcome == PlanOutcome::Success;
  out.pt_ms = res.time_ms;
  out.length = out.solved ? res.path_length : NAN;
  out.ta = res.ta_evaluations;
  double t = 0;
  for (const auto& p : res.phases) {  // Bi-RRT, RRT* and LTO each end with a better path
    t += p.time_ms;
    if (!p.exit.empty() && p.exit != "stopped" && p.path_length > 0) out.curve.emplace_back(t, p.path_length);
  }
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

}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv, {"size", "missions", "budget", "presets", "planners", "seed"}, {});
    const double size = args.get("size") ? cli::parse_double("--size", *args.get("size")) : 100.0;
    const int n = args.get("missions") ? cli::parse_int("--missions", *args.get("missions")) : 30;
    const double budget = args.get("budget") ? cli::parse_double("--budget", *args.get("budget")) : 1.0;
    const uint64_t seed = args.get("seed") ? cli::parse_int("--seed", *args.get("seed")) : 1;
    const auto split = [](const std::string& s) {
      std::vector<std::string> out;
      std::stringstream ss(s);
      for (std::string v; std::getline(ss, v, ',');) out.push_back(v);
      return out;
    };
    const auto presets = split(args.get("presets").value_or("PS3,PS13,PS18,DoPC"));
    const auto planners = split(args.get("planners").value_or("RRTConnect,RRTstar,InformedRRTstar,BiTRRT,BITstar"));
    for (const auto& p : presets)
      if (!find_parameter_set(p)) throw InputError("--presets", "unknown parameter set '" + p + "'");
    ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
    ompl::RNG::setSeed(seed);

    synthetic::RoughTerrainOptions opt;
    opt.size = size;
    opt.seed = seed;
    auto map = TerrainMap::build(synthetic::rough_terrain(opt));
    const TerrainAssessor ta(map, VehicleModel{});
    const auto missions = bench::random_missions(ta, n, 35.0, seed + 13);

    std::map<std::string, std::vector<Run>> runs;
    std::vector<std::string> order;
    for (const auto& p : presets) {
      order.push_back("MUONS " + p);
      for (std::size_t i = 0; i < missions.size(); ++i) runs[order.back()].push_back(run_muons(p, map, missions[i], 1000 + i, budget));
      std::fprintf(stderr, "bench: %s done\n", order.back().c_str());
    }
    for (const auto& p : planners) {
      order.push_back("OMPL " + p);
      for (const auto& m : missions) runs[order.back()].push_back(run_ompl(p, map, m, budget));
      std::fprintf(stderr, "bench: %s done\n", order.back().c_str());
    }

    std::ostringstream md;
    md << "Machine: " << bench::cpu_model() << ", " << std::thread::hardware_concurrency() << " hardware threads; "
       << "terrain: procedural rough terrain " << size << " x " << size << " m at 0.1 m, seed " << seed << "; "
       << missions.size() << " random 35 m missions; time budget " << budget << " s per plan for every planner.\n\n"
       << "| planner | SR (95 % CI) | median PT | p95 PT | median length | median excess (IQR) | median TA evals |\n"
       << "|---|---:|---:|---:|---:|---:|---:|\n";
    for (const auto& name : order) {
      const auto& rs = runs[name];
      std::vector<double> pt, len, ex, tae;
      int ok = 0;
      for (const Run& r : rs) {
        pt.push_back(r.pt_ms);
        tae.push_back(static_cast<double>(r.ta));
        if (!r.solved) continue;
        ++ok;
        len.push_back(r.length);
        ex.push_back(r.length - 35.0);
      }
      const auto [lo, hi] = wilson(ok, static_cast<int>(rs.size()));
      md << "| " << name << " | " << fmt(static_cast<double>(ok) / rs.size(), 2) << " (" << fmt(lo, 2) << "–" << fmt(hi, 2)
         << ") | " << fmt(bench::percentile(pt, 0.5)) << " ms | " << fmt(bench::percentile(pt, 0.95)) << " ms | "
         << fmt(bench::percentile(len, 0.5), 2) << " m | " << fmt(bench::percentile(ex, 0.5), 2) << " m ("
         << fmt(bench::percentile(ex, 0.75) - bench::percentile(ex, 0.25), 2) << ") | " << fmt(bench::percentile(tae, 0.5), 0)
         << " |\n";
    }
    // Time to equal quality against MUONS PS3, per mission, both ways.
    const std::string ref = "MUONS " + presets.front();
    md << "\nTime to equal quality, per mission, against " << ref << " (median over the missions where it is reached):\n\n"
       << "| planner | reaches " << ref << "'s length | median time to it | " << ref << " reaches its length | median time for "
       << ref << " |\n|---|---:|---:|---:|---:|\n";
    for (const auto& name : order) {
      if (name == ref) continue;
      std::vector<double> to_ref, ref_to;
      int reached = 0, reverse = 0, both = 0;
      for (std::size_t i = 0; i < missions.size(); ++i) {
        const Run &a = runs[name][i], &r = runs[ref][i];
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
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-bench-ompl: error: %s\n", e.what());
    return 2;
  }
}
