// Bi-RRT's focus (PlanOptions::birrt_focus_iterations): when the cap ends a search without
// the trees meeting, more iterations sample only around where they came nearest.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>

#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// A 6 m thick, 1.2 m high ridge along x = 0 across the map, crossed by one corridor w wide
// with a jog in the middle: from y = 0 west of x = 0 to y = 2 east of it. A straight edge
// cannot pass the jog; a tree must first put a vertex in it, a square metre or so that
// uniform samples seldom hit and whose samples the trees' outer vertices mostly claim.
std::shared_ptr<const TerrainMap> jog_map() {
  static auto map = test::heightfield_map(-15, -12, 15, 12, [](double x, double y) {
    const double h = 0.65, jog = 2.0;
    const bool west_leg = x <= 0 && std::abs(y) < h, east_leg = x >= 0 && std::abs(y - jog) < h;
    const bool bend = std::abs(x) < h && y > -h && y < jog + h;
    return (std::abs(x) < 3.0 && !west_leg && !east_leg && !bend) ? 1.2 : 0.0;
  });
  return map;
}

PlanRequest across(uint64_t seed, int cap, int focus) {
  PlanRequest r;
  r.start = {-10, -6};
  r.goal = {10, -6};
  r.params = *find_parameter_set("PS3");
  r.seed = seed;
  r.options.partial_extensions = true;
  r.options.birrt_max_iterations = cap;
  r.options.birrt_focus_iterations = focus;
  return r;
}

TEST(BiRrtFocus, JoinsTreesThatTheCapLeftApartAndChangesNoPlanJoinedWithinIt) {
  int plain = 0, focused = 0, joined_in_focus = 0, uniform = 0;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    uniform += plan(jog_map(), across(seed, 1300, 0)).outcome == PlanOutcome::Success;
    const PlanResult a = plan(jog_map(), across(seed, 300, 0));
    const PlanResult b = plan(jog_map(), across(seed, 300, 1000));
    ASSERT_FALSE(a.phases.empty());
    ASSERT_FALSE(b.phases.empty());
    plain += a.outcome == PlanOutcome::Success;
    focused += b.outcome == PlanOutcome::Success;
    if (a.outcome == PlanOutcome::Success) {
      // Joined within the cap: the focus never ran, and the plan is the same to the bit.
      ASSERT_EQ(b.outcome, PlanOutcome::Success) << "seed " << seed;
      EXPECT_EQ(b.phases[0].exit, "joined");
      ASSERT_EQ(a.waypoints.size(), b.waypoints.size()) << "seed " << seed;
      for (std::size_t i = 0; i < a.waypoints.size(); ++i) {
        EXPECT_EQ(a.waypoints[i].x, b.waypoints[i].x);
        EXPECT_EQ(a.waypoints[i].y, b.waypoints[i].y);
      }
      continue;
    }
    EXPECT_EQ(a.outcome, PlanOutcome::NoPath);
    EXPECT_EQ(a.message.find("focused"), std::string::npos) << a.message;
    EXPECT_EQ(a.phases[0].iterations, 300);
    if (b.outcome == PlanOutcome::Success) {
      ++joined_in_focus;
      EXPECT_EQ(b.phases[0].exit, "focused");
      EXPECT_GT(b.phases[0].iterations, 300);
      EXPECT_LE(b.phases[0].iterations, 1300);
    } else {
      EXPECT_EQ(b.phases[0].iterations, 1300);
      EXPECT_NE(b.message.find("within 300 iterations and 1000 more focused where its trees came nearest"), std::string::npos)
          << b.message;
    }
  }
  // Few seeds cross the jog within 300 iterations; 1,000 more focused where the trees came
  // nearest join more of the others than 1,000 more spread over the whole map.
  EXPECT_LE(plain, 10);
  EXPECT_GE(joined_in_focus, 2);
  EXPECT_EQ(focused, plain + joined_in_focus);
  EXPECT_GT(focused, uniform) << "focused " << focused << ", the same iterations uniform " << uniform << ", 300 alone " << plain;
  std::printf("of 20 seeds: %d within 300 iterations, %d with 1,000 more uniform, %d with 1,000 more focused\n", plain, uniform, focused);
}

TEST(BiRrtFocus, IsRefusedOutsideItsRangeNamingTheField) {
  PlanRequest r = across(1, 300, -1);
  try {
    plan(jog_map(), r);
    FAIL() << "a negative focus was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "options.birrt_focus_iterations");
  }
  r.options.birrt_focus_iterations = PlanOptions::kMaxBirrtIterations + 1;
  EXPECT_THROW(r.options.validate(), InputError);
}

}  // namespace
}  // namespace muons
