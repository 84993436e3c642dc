// The second search at a vehicle's capability: a plan that finds no way within the vehicle's
// limits (NoPath) searches again at its limits without the margin (PlanRequest::capability).
#include <gtest/gtest.h>

#include <string>

#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/synthetic_terrain.hpp"

namespace muons {
namespace {

// Flat ground with a step of kStep m across the whole map at x = 0: rougher than the
// vehicle's limit below, within the capability's.
constexpr double kStep = 0.15;
constexpr double kVehicleRoughness = 0.12, kCapabilityRoughness = 0.19;

std::shared_ptr<const TerrainMap> step_map() {
  static auto map = TerrainMap::build(
      synthetic::sample_heightfield(-10, -5, 10, 5, 0.1, [](double x, double) { return x > 0 ? kStep : 0.0; }));
  return map;
}

VehicleModel vehicle() {
  VehicleModel v;
  v.roughness_limit = kVehicleRoughness;
  return v;
}

CapabilityLimits capability(double roughness) {
  const VehicleModel v = vehicle();
  return {v.roll_limit, v.pitch_min, v.pitch_max, roughness, v.ground_clearance};
}

PlanRequest across(double goal_x, uint64_t seed = 3) {
  PlanRequest r;
  r.start = {-7, 0};
  r.goal = {goal_x, 0};
  r.params = *find_parameter_set("PS3");
  r.vehicle = vehicle();
  r.seed = seed;
  r.options.birrt_max_iterations = 3000;  // the step blocks every way: a NoPath comes soon
  return r;
}

TEST(CapabilitySearch, NoPathWithinTheLimitsSearchesAgainAtTheCapability) {
  const auto map = step_map();
  PlanRequest req = across(7);
  const PlanResult within = plan(map, req);
  ASSERT_EQ(within.outcome, PlanOutcome::NoPath) << "the step is rougher than the vehicle's limit: " << within.message;
  EXPECT_FALSE(within.at_capability);

  req.capability = capability(kCapabilityRoughness);
  const PlanResult res = plan(map, req);
  ASSERT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  EXPECT_TRUE(res.at_capability);
  EXPECT_NE(res.message.find("no path within the vehicle's limits"), std::string::npos) << res.message;
  EXPECT_NE(res.message.find("searched again at its capability"), std::string::npos) << res.message;
  EXPECT_GT(res.ta_evaluations, within.ta_evaluations) << "both searches counted";
  EXPECT_FALSE(res.frontier) << "the second search found a path";
  // The path keeps the capability's limits and crosses what the vehicle's own refuse.
  const TerrainAssessor at_capability(map, req.capability->applied_to(req.vehicle));
  const TerrainAssessor within_limits(map, req.vehicle);
  EXPECT_EQ(first_invalid_segment(at_capability, res.waypoints, 0.25), -1);
  EXPECT_NE(first_invalid_segment(within_limits, res.waypoints, 0.25), -1);
  EXPECT_GT(res.waypoints.back().z, kStep - 0.02) << "it ends above the step";
}

TEST(CapabilitySearch, APlanThatSucceedsWithinTheLimitsIsUnchanged) {
  const auto map = step_map();
  PlanRequest req = across(-1, 5);  // both ends below the step
  req.options.birrt_max_iterations = 20000;
  const PlanResult plain = plan(map, req);
  req.capability = capability(kCapabilityRoughness);
  const PlanResult with = plan(map, req);
  ASSERT_EQ(plain.outcome, PlanOutcome::Success) << plain.message;
  EXPECT_FALSE(with.at_capability);
  EXPECT_EQ(with.message, plain.message);
  ASSERT_EQ(with.waypoints.size(), plain.waypoints.size());
  for (std::size_t i = 0; i < plain.waypoints.size(); ++i) {
    EXPECT_EQ(with.waypoints[i].x, plain.waypoints[i].x);
    EXPECT_EQ(with.waypoints[i].y, plain.waypoints[i].y);
  }
  EXPECT_EQ(with.ta_evaluations, plain.ta_evaluations);
}

TEST(CapabilitySearch, NoPathAtTheCapabilityEitherSaysBoth) {
  const auto map = step_map();
  PlanRequest req = across(7);
  req.capability = capability(0.13);  // looser than the vehicle's, still under the step
  const PlanResult res = plan(map, req);
  EXPECT_EQ(res.outcome, PlanOutcome::NoPath);
  EXPECT_TRUE(res.at_capability);
  ASSERT_TRUE(res.frontier);
  EXPECT_NE(res.message.find("no path within the vehicle's limits (bi-rrt found no path"), std::string::npos) << res.message;
  EXPECT_NE(res.message.find("searched again at its capability: bi-rrt found no path"), std::string::npos) << res.message;

  // A capability no looser than the vehicle runs no second search.
  req.capability = capability(kVehicleRoughness);
  const PlanResult same = plan(map, req);
  EXPECT_EQ(same.outcome, PlanOutcome::NoPath);
  EXPECT_FALSE(same.at_capability);
}

TEST(CapabilitySearch, ACapabilityTighterThanTheVehicleIsAnInputError) {
  PlanRequest req = across(7);
  req.capability = capability(0.1);
  try {
    plan(step_map(), req);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "capability.roughness_limit");
    EXPECT_NE(std::string(e.what()).find("tighter than the vehicle's own limit"), std::string::npos) << e.what();
  }
  req.capability = capability(kCapabilityRoughness);
  req.capability->pitch_max = 2.0;  // beyond what any vehicle's limit may be
  try {
    plan(step_map(), req);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "capability.pitch_max");
  }
  req.capability = capability(kCapabilityRoughness);
  req.vehicle.length = -1;  // the vehicle's own field is named as the vehicle's
  try {
    plan(step_map(), req);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle.length");
  }
  req.vehicle = vehicle();
  req.capability->ground_clearance = 0.1;  // the vehicle checks none
  try {
    plan(step_map(), req);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "capability.ground_clearance");
  }
}

TEST(CapabilitySearch, ALimitTheCallerSetsIsHeldInTheCapability) {
  VehicleModel v = vehicle();
  CapabilityLimits c = capability(kCapabilityRoughness);
  v.roughness_limit = 0.1;
  c.hold(&VehicleModel::roughness_limit, v);
  EXPECT_EQ(c.roughness_limit, 0.1);
  const CapabilityLimits held = c;
  v.length = 2;  // not a limit: nothing to hold
  c.hold(&VehicleModel::length, v);
  EXPECT_EQ(c, held);
  CapabilityLimits want = capability(kCapabilityRoughness);
  want.roughness_limit = 0.1;
  EXPECT_EQ(c, want) << "only the roughness limit was held";
}

TEST(CapabilitySearch, TheSecondSearchKeepsToTheTimeBudget) {
  PlanRequest req = across(7);
  req.options.birrt_max_iterations = 1000000;  // only the budget ends the first search
  req.options.time_budget_s = 0.3;
  req.capability = capability(kCapabilityRoughness);
  const PlanResult res = plan(step_map(), req);
  EXPECT_EQ(res.outcome, PlanOutcome::TimedOut) << "a stopped search is not a NoPath: no second one";
  EXPECT_FALSE(res.at_capability);
}

}  // namespace
}  // namespace muons
