#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "drive.hpp"
#include "husky.hpp"
#include "muons/error.hpp"
#include "test_heightmaps.hpp"

namespace muons::sim {
namespace {

using test::plane;
using test::step_up;

TEST(Husky, DrivesStraightOnFlatGround) {
  const Heightmap flat = plane(30, 0);
  Husky husky(flat);
  husky.place(-6, 0, 0);
  const HuskyState s0 = husky.state();
  EXPECT_NEAR(s0.z, 0.13228, 0.03);  // base_link height above the ground at rest
  const int steps = static_cast<int>(10.0 / husky.params().time_step);
  for (int i = 0; i < steps; ++i) husky.step({1.0, 0.0});
  const HuskyState s = husky.state();
  const double dist = std::hypot(s.x - s0.x, s.y - s0.y);
  EXPECT_NEAR(dist, 10.0, 0.5);  // 1 m/s for 10 s, within 5 %
  EXPECT_LT(std::abs(s.yaw - s0.yaw), 0.05);
  EXPECT_NEAR(s.speed, 1.0, 0.05);
}

// A plan that ends short of the mission's goal (a goal tolerance) is judged at the goal: it
// succeeds when the Husky comes within the goal tolerance of it, and ends short_of_goal at
// the path's end otherwise.
TEST(Husky, APathEndingShortOfTheGoalIsJudgedAtTheGoal) {
  const Heightmap flat = plane(30, 0);
  for (const double gap : {0.4, 1.8}) {
    Husky husky(flat);
    husky.place(-6, 0, 0);
    DriveOptions o;
    o.goal = Eigen::Vector2d(4 + gap, 0);
    const DriveResult r = drive_path(husky, flat, {{-6, 0}, {4, 0}}, o);
    const double to_end = std::hypot(r.final_state.x - 4, r.final_state.y);
    const double to_goal = std::hypot(r.final_state.x - 4 - gap, r.final_state.y);
    if (gap < o.goal_tolerance) {
      EXPECT_EQ(r.outcome, DriveOutcome::Success) << gap;
      EXPECT_LE(to_goal, o.goal_tolerance);
      EXPECT_LT(to_end, o.goal_tolerance) << "it drove on towards the path's end";
    } else {
      EXPECT_EQ(r.outcome, DriveOutcome::ShortOfGoal) << gap;
      EXPECT_STREQ(drive_outcome_name(r.outcome), "short_of_goal");
      EXPECT_LE(to_end, o.end_reached + 0.05);
      EXPECT_GT(to_goal, o.goal_tolerance);
    }
  }
  // The path's own end as the goal: today's judgement, to the step.
  Husky a(flat), b(flat);
  a.place(-6, 0, 0);
  b.place(-6, 0, 0);
  DriveOptions at_end;
  at_end.goal = Eigen::Vector2d(4, 0);
  const DriveResult plain = drive_path(a, flat, {{-6, 0}, {4, 0}});
  const DriveResult judged = drive_path(b, flat, {{-6, 0}, {4, 0}}, at_end);
  EXPECT_EQ(plain.outcome, DriveOutcome::Success);
  EXPECT_EQ(plain.time_s, judged.time_s);
  EXPECT_EQ(plain.traversed, judged.traversed);
}

// A drive's hook (a live trial's scans and plans) is called every `every` m covered, and a
// path it returns is driven from where the Husky is: here a detour 3 m north to the same goal.
TEST(Husky, AHookReplacesThePathDrivenEveryFewMetres) {
  const Heightmap flat = plane(30, 0);
  Husky husky(flat);
  husky.place(-6, 0, 0);
  DriveOptions o;
  o.goal = Eigen::Vector2d(6, 0);
  std::vector<Eigen::Vector2d> calls;
  DriveHook hook;
  hook.every = 2;
  hook.call = [&](const HuskyState& s) -> std::optional<std::vector<Eigen::Vector2d>> {
    calls.emplace_back(s.x, s.y);
    if (calls.size() != 1) return std::nullopt;  // the detour, once
    return std::vector<Eigen::Vector2d>{{s.x, s.y}, {s.x + 1, 0}, {0, 3}, {4, 3}, {6, 0}};
  };
  const DriveResult r = drive_path(husky, flat, {{-6, 0}, {6, 0}}, o, hook);
  EXPECT_EQ(r.outcome, DriveOutcome::Success);
  double north = 0;
  for (const auto& p : r.trajectory) north = std::max(north, p.y());
  EXPECT_GT(north, 2.5) << "the detour was driven";
  ASSERT_GE(calls.size(), 3u);
  EXPECT_NEAR(calls[0].x(), -4, 0.3);  // 2 m from the start
  for (std::size_t i = 1; i < calls.size(); ++i) EXPECT_NEAR((calls[i] - calls[i - 1]).norm(), 2, 0.35);
  EXPECT_GT(r.traversed, 13.5);  // longer than the 12 m straight line
  // No hook: the straight line, never called.
  Husky plain(flat);
  plain.place(-6, 0, 0);
  const DriveResult straight = drive_path(plain, flat, {{-6, 0}, {6, 0}}, o);
  EXPECT_EQ(straight.outcome, DriveOutcome::Success);
  EXPECT_LT(straight.traversed, 12.5);
}

// Flat ground that turns into a ramp (x in [0, 3]) of the given angle, then a plateau.
Heightmap ramp(double degrees) {
  Heightmap h = plane(30, 0);
  const double t = std::tan(degrees * M_PI / 180);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) h.at(i, j) = static_cast<float>(t * std::clamp(h.x(i), 0.0, 3.0));
  return h;
}

TEST(Husky, ClimbsA40DegreeRampButGetsStuckAt50) {
  for (double deg : {40.0, 50.0}) {
    const Heightmap h = ramp(deg);
    Husky husky(h);
    husky.place(-3, 0, 0);
    DriveOptions o;
    o.stuck_seconds = 5;
    const DriveResult r = drive_path(husky, h, {{-3, 0}, {8, 0}}, o);
    if (deg < 45) {  // tan(40 deg) < mu = 1
      EXPECT_EQ(r.outcome, DriveOutcome::Success) << deg << ": " << drive_outcome_name(r.outcome);
    } else {
      EXPECT_TRUE(r.outcome == DriveOutcome::Stuck || r.outcome == DriveOutcome::RolledOver) << drive_outcome_name(r.outcome);
      EXPECT_LT(r.final_state.x, 1.5);  // no further than the foot of the ramp
    }
  }
}

DriveResult drive_into_step(double height, double from, int recoveries) {
  const Heightmap h = step_up(height);
  Husky husky(h);
  husky.place(from, 0, 0);
  DriveOptions o;
  o.recovery.attempts = recoveries;
  return drive_path(husky, h, {{from, 0}, {6, 0}}, o);
}

// Where the drive stalls, a recovery backs the Husky straight up 1 m and it tracks the path
// again; without one left (or none given, the paper's trial) the stall ends it stuck. The
// time the recoveries take is not held against the drive: a 25 cm step stops it three times
// over 37 s, past the 30 s a 9 m path is given, and it still ends stuck, not timed out.
TEST(Husky, AStallIsBackedOutOfAndTriedAgainAsOftenAsRecoveriesAllow) {
  const DriveResult none = drive_into_step(0.25, -3, 0), two = drive_into_step(0.25, -3, 2);
  EXPECT_EQ(none.outcome, DriveOutcome::Stuck);
  EXPECT_EQ(none.recoveries, 0);
  EXPECT_EQ(two.outcome, DriveOutcome::Stuck) << drive_outcome_name(two.outcome);
  EXPECT_EQ(two.recoveries, 2);
  EXPECT_GT(two.time_s, 30 + 1);
  // Each backup shows in the trajectory as a retreat of 1 m from the step's foot.
  const auto retreats = [](const DriveResult& r) {
    int n = 0;
    bool back = false;
    double front = -1e9;
    for (const auto& p : r.trajectory) {
      front = std::max(front, p.x());
      if (!back && p.x() < front - 0.9) ++n, back = true;
      if (back && p.x() > front - 0.2) back = false;
    }
    return n;
  };
  EXPECT_EQ(retreats(none), 0);
  EXPECT_EQ(retreats(two), 2);
  EXPECT_GT(two.traversed, none.traversed + 2 * 2 * 0.9);  // each backup is driven twice
  // A stall the second approach passes: a 20 cm step met from standing starts a few
  // centimetres apart, where the first approach stalls on some and not on others.
  int rescued = 0;
  for (double from = -0.60; from < -0.495; from += 0.01) {
    const DriveResult once = drive_into_step(0.20, from, 0), again = drive_into_step(0.20, from, 2);
    if (once.outcome == DriveOutcome::Success) {  // never stalled: the recoveries change nothing
      EXPECT_EQ(again.outcome, DriveOutcome::Success) << from;
      EXPECT_EQ(again.recoveries, 0) << from;
      EXPECT_EQ(again.time_s, once.time_s) << from;
    } else if (once.outcome == DriveOutcome::Stuck && again.outcome == DriveOutcome::Success) {
      ++rescued;
      EXPECT_GE(again.recoveries, 1) << from;
    }
  }
  EXPECT_GE(rescued, 1) << "no stall on the 20 cm step was backed out of";
  EXPECT_NO_THROW(validate_recoveries(0, "f"));
  EXPECT_NO_THROW(validate_recoveries(DriveOptions::StallRecovery::kMaxAttempts, "f"));
  EXPECT_THROW(validate_recoveries(-1, "drive_recoveries"), InputError);
  EXPECT_THROW(validate_recoveries(DriveOptions::StallRecovery::kMaxAttempts + 1, "drive_recoveries"), InputError);
  EXPECT_EQ(DriveOptions{}.recovery.attempts, 0);  // the paper's trial by default
}

TEST(Husky, RollsOverWhereTheGroundTiltsBeyondItsTippingAngle) {
  // Flat along y = 0 where it starts; beyond x = 2 the ground is tilted sideways by 60 deg.
  HuskyParams p;
  p.friction = 3.0;  // grip enough that it tips rather than slides
  Heightmap h = plane(30, 0);
  const double t = std::tan(60 * M_PI / 180);
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) h.at(i, j) = static_cast<float>(t * h.y(j) * std::clamp(h.x(i) / 2, 0.0, 1.0));
  Husky husky(h, p);
  husky.place(-4, 0, 0);
  EXPECT_GT(husky.state().up_z, 0.99);  // upright on the flat part
  const DriveResult r = drive_path(husky, h, {{-4, 0}, {10, 0}});
  EXPECT_EQ(r.outcome, DriveOutcome::RolledOver) << drive_outcome_name(r.outcome);
  EXPECT_GT(r.time_s, 2.0);  // on the tilted ground, not at the start
}

TEST(PurePursuit, FollowsACircleWithinTwentyCentimetres) {
  const Heightmap flat = plane(30, 0);
  Husky husky(flat);
  const double R = 5.0;
  std::vector<Eigen::Vector2d> circle;
  for (int k = 0; k <= 400; ++k) {
    const double a = -M_PI / 2 + 2 * M_PI * k / 400.0 * 1.05;  // a bit more than a lap
    circle.emplace_back(R * std::cos(a), R * std::sin(a) + 0.0);
  }
  husky.place(circle[0].x(), circle[0].y(), 0.0);  // on the circle, facing along it
  DriveOptions o;
  o.goal_tolerance = 0.3;
  const DriveResult r = drive_path(husky, flat, circle, o);
  ASSERT_EQ(r.outcome, DriveOutcome::Success) << drive_outcome_name(r.outcome);
  double worst = 0;
  for (std::size_t i = 20; i < r.trajectory.size(); ++i)  // after the first two seconds
    worst = std::max(worst, std::abs(r.trajectory[i].head<2>().norm() - R));
  EXPECT_LT(worst, 0.2);
  EXPECT_NEAR(r.traversed, 2 * M_PI * R * 1.05, 1.5);
}

}  // namespace
}  // namespace muons::sim
