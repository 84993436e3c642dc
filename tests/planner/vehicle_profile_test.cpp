// Vehicle profiles: the built-in ones, JSON files, and errors that name the field.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/vehicle_profile.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

std::string field_of(const std::string& json) {
  try {
    parse_vehicle_profile(json, "p.json");
  } catch (const InputError& e) {
    return e.field();
  }
  return "(accepted)";
}

TEST(VehicleProfile, BuiltInsAreTheMeasuredHuskyFirstAndThePapersHusky) {
  const auto& all = builtin_vehicle_profiles();
  ASSERT_GE(all.size(), 2u);
  EXPECT_EQ(all[0].name, kDefaultVehicleProfile);
  const VehicleProfile* paper = find_builtin_profile("husky-paper");
  ASSERT_NE(paper, nullptr);
  // husky-paper is the request before profiles: the paper's vehicle and planner.
  PlanRequest before, with_paper;
  paper->apply_to(with_paper);
  EXPECT_EQ(with_paper.vehicle.roughness_limit, before.vehicle.roughness_limit);
  EXPECT_EQ(with_paper.vehicle.ground_clearance, 0);
  EXPECT_EQ(with_paper.options.partial_extensions, before.options.partial_extensions);
  EXPECT_EQ(with_paper.options.birrt_max_iterations, before.options.birrt_max_iterations);
  EXPECT_EQ(with_paper.options.refine_evaluations, 0);
  EXPECT_EQ(with_paper.goal_tolerance, 0);
  // husky: never looser than the paper's angles, stricter on roughness, checks the belly.
  const VehicleProfile* husky = find_builtin_profile("husky");
  ASSERT_NE(husky, nullptr);
  EXPECT_LT(husky->vehicle.roughness_limit, paper->vehicle.roughness_limit);
  EXPECT_GT(husky->vehicle.ground_clearance, 0);
  EXPECT_LE(husky->vehicle.roll_limit, paper->vehicle.roll_limit);
  EXPECT_GE(husky->vehicle.pitch_min, paper->vehicle.pitch_min);
  EXPECT_LE(husky->vehicle.pitch_max, paper->vehicle.pitch_max);
  EXPECT_TRUE(husky->planner.partial_extensions);
  EXPECT_GT(husky->planner.refine_evaluations, 0);
  // Its capability is the measurement without the margin: the limits / 0.9 where no paper
  // angle caps them; the paper's Husky searches only once.
  ASSERT_TRUE(husky->capability);
  EXPECT_NEAR(husky->capability->roughness_limit, husky->vehicle.roughness_limit / 0.9, 1e-12);
  EXPECT_NEAR(husky->capability->ground_clearance, husky->vehicle.ground_clearance / 0.9, 1e-12);
  EXPECT_EQ(husky->capability->pitch_max, paper->vehicle.pitch_max) << "0.9 x 46.7 deg is under the paper's 45 deg, 46.7 is not";
  EXPECT_EQ(husky->capability->roll_limit, paper->vehicle.roll_limit);
  EXPECT_NO_THROW(husky->capability->validate(husky->vehicle, "capability"));
  EXPECT_FALSE(paper->capability);
  PlanRequest with_husky;
  husky->apply_to(with_husky);
  ASSERT_TRUE(with_husky.capability);
  EXPECT_EQ(with_husky.capability->roughness_limit, husky->capability->roughness_limit);
  EXPECT_EQ(find_builtin_profile("nope"), nullptr);
}

TEST(VehicleProfile, JsonRoundTripsAndTakesProtobufsCamelCase) {
  for (const auto& p : builtin_vehicle_profiles()) {
    const VehicleProfile back = parse_vehicle_profile(vehicle_profile_json(p), p.name);
    EXPECT_EQ(vehicle_profile_json(back), vehicle_profile_json(p));
  }
  const VehicleProfile rover = parse_vehicle_profile(R"({"name": "rover", "description": "3 m rover",
      "vehicle": {"length": 3.0, "width": 2.7, "roughnessLimit": 0.5, "bodyHeight": 1.5},
      "planner": {"refineEvaluations": 1000}})", "rover.json");
  EXPECT_EQ(rover.name, "rover");
  EXPECT_EQ(rover.vehicle.length, 3.0);
  EXPECT_EQ(rover.vehicle.roughness_limit, 0.5);
  EXPECT_EQ(rover.vehicle.body_height, 1.5);
  EXPECT_EQ(rover.vehicle.roll_limit, VehicleModel{}.roll_limit);  // unset: the paper's
  EXPECT_EQ(rover.planner.refine_evaluations, 1000);
  EXPECT_FALSE(rover.capability) << "a profile gives a capability only when it says so";
  const VehicleProfile measured = parse_vehicle_profile(R"({"name": "m", "vehicle": {"roughnessLimit": 0.1},
      "capability": {"roughness_limit": 0.15}})", "m.json");
  ASSERT_TRUE(measured.capability);
  EXPECT_EQ(measured.capability->roughness_limit, 0.15);
  EXPECT_EQ(measured.capability->pitch_max, measured.vehicle.pitch_max) << "unset: the vehicle's own limit";
  EXPECT_EQ(vehicle_profile_json(parse_vehicle_profile(vehicle_profile_json(measured), "m")), vehicle_profile_json(measured));
  // Unset planner settings are the measured ones, not the paper's.
  EXPECT_EQ(rover.planner.partial_extensions, find_builtin_profile("husky")->planner.partial_extensions);
}

TEST(VehicleProfile, BadProfilesNameTheField) {
  EXPECT_EQ(field_of(R"({"vehicle": {}})"), "p.json: name");
  EXPECT_EQ(field_of(R"({"name": "Big Rover"})"), "p.json: name");
  EXPECT_EQ(field_of(R"({"name": "r", "vehicle": {"roll_limit": 2}})"), "p.json: vehicle.roll_limit");
  EXPECT_EQ(field_of(R"({"name": "r", "vehicle": {"width": "wide"}})"), "p.json: vehicle.width");
  EXPECT_EQ(field_of(R"({"name": "r", "vehicle": {"wheels": 6}})"), "p.json: vehicle.wheels");
  EXPECT_EQ(field_of(R"({"name": "r", "planner": {"birrt_max_iterations": 0}})"), "p.json: planner.birrt_max_iterations");
  EXPECT_EQ(field_of(R"({"name": "r", "planner": {"birrt_max_iterations": 1.5}})"), "p.json: planner.birrt_max_iterations");
  EXPECT_EQ(field_of(R"({"name": "r", "planner": {"partial_extensions": 1}})"), "p.json: planner.partial_extensions");
  EXPECT_EQ(field_of(R"({"name": "r", "planner": {"birrt_focus_iterations": -1}})"), "p.json: planner.birrt_focus_iterations");
  // Beyond the field's type: refused as out of range, not wrapped to a value that would pass.
  EXPECT_EQ(field_of(R"({"name": "r", "planner": {"birrt_focus_iterations": 4294967296}})"),
            "p.json: planner.birrt_focus_iterations");
  EXPECT_EQ(field_of(R"({"name": "r", "planner": {"birrt_max_iterations": 4294967297}})"), "p.json: planner.birrt_max_iterations");
  EXPECT_EQ(field_of(R"({"name": "r", "colour": "red"})"), "p.json: colour");
  EXPECT_EQ(field_of(R"({"name": "r", "capability": {"roughness_limit": 0.1}})"), "p.json: capability.roughness_limit")
      << "tighter than the vehicle's 0.19";
  EXPECT_EQ(field_of(R"({"name": "r", "capability": {"length": 2}})"), "p.json: capability.length");
  // Read only with a clearance check, the wheel layout is stored all the same: checked always.
  EXPECT_EQ(field_of(R"({"name": "r", "vehicle": {"wheelbase": -1}})"), "p.json: vehicle.wheelbase");
  VehicleModel nan_wheels;
  nan_wheels.tyre_radius = std::nan("");
  EXPECT_THROW(nan_wheels.validate(), InputError);
  EXPECT_EQ(field_of(R"({"name": "r", "name": "s"})"), "p.json");
  EXPECT_EQ(field_of(R"({"name": "r",)"), "p.json");
  EXPECT_EQ(field_of(R"([1, 2])"), "p.json: profile");
  EXPECT_EQ(field_of(R"({"name": "r", "vehicle": {"length": 1e999}})"), "p.json");
}

TEST(VehicleProfile, AFileHoldsOneProfileOrAList) {
  test::TempDir dir;
  std::ofstream(dir.file("one.json")) << R"({"name": "a", "vehicle": {"length": 1.2}})";
  std::ofstream(dir.file("many.json")) << R"({"profiles": [{"name": "a"}, {"name": "b", "planner": {"w_turn": 3, "w_terrain": 0.5}}]})";
  std::ofstream(dir.file("bad.json")) << R"({"profiles": [{"name": "a"}, {"name": "b", "planner": {"w_turn": -3}}]})";
  EXPECT_EQ(load_vehicle_profiles(dir.file("one.json")).at(0).vehicle.length, 1.2);
  const auto many = load_vehicle_profiles(dir.file("many.json"));
  ASSERT_EQ(many.size(), 2u);
  EXPECT_EQ(many[1].planner.w_turn, 3);
  EXPECT_EQ(many[1].planner.w_terrain, 0.5);
  try {
    load_vehicle_profiles(dir.file("bad.json"));
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), dir.file("bad.json") + ": profiles[1]: planner.w_turn");
  }
  EXPECT_THROW(load_vehicle_profiles(dir.file("absent.json")), InputError);
}

}  // namespace
}  // namespace muons
