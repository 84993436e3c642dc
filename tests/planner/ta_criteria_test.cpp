// TA's criteria are a list: a caller's own criterion is one small type and one line that
// adds it, and TA and the planner then refuse what it refuses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/terrain_assessor.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// A maximum step height: the ground under the footprint may rise no more than `limit` m
// above its lowest point, measured along the fitted plane's normal.
class MaxStep final : public TaCriterion {
 public:
  explicit MaxStep(double limit) : limit_(limit) {}
  TaReason reason() const override { return TaReason{"step"}; }
  bool fails(const Footprint& f) const override {
    double lo = 1e300, hi = -1e300;
    for (const FootprintPoint& p : f.points) {
      const double h = f.fit->normal.dot(p.d - f.fit->mean);
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
    return hi - lo > limit_;
  }

 private:
  double limit_;
};

// Flat ground with an 8 cm kerb, 0.3 m wide, across x = 2 for |y| < 1.5: too low for the
// standard criteria (roughness limit 0.19 m) to mind.
std::shared_ptr<const TerrainMap> kerb_map() {
  return test::heightfield_map(-6, -6, 6, 6, [](double x, double y) {
    return std::abs(x - 2) < 0.15 && std::abs(y) < 1.5 ? 0.08 : 0.0;
  });
}

TaCriteria with_max_step(double limit) {
  TaCriteria criteria = standard_ta_criteria();
  criteria.push_back(std::make_shared<MaxStep>(limit));  // the one registration line
  return criteria;
}

TEST(TaCriteria, ACallersCriterionRefusesWhatTheStandardOnesPass) {
  const auto map = kerb_map();
  const TerrainAssessor standard(map, VehicleModel{}), strict(map, VehicleModel{}, with_max_step(0.05));
  const Assessment on_kerb = standard.assess(2, 0, 0), refused = strict.assess(2, 0, 0);
  EXPECT_TRUE(on_kerb.traversable) << ta_reason_name(on_kerb.reason);
  EXPECT_FALSE(refused.traversable);
  EXPECT_STREQ(ta_reason_name(refused.reason), "step");
  EXPECT_NEAR(refused.pose.pitch, on_kerb.pose.pitch, 1e-12);  // judged on the same fit
  // Off the kerb, and on it for a looser limit, the extra criterion passes.
  EXPECT_TRUE(strict.assess(-2, 0, 0).traversable);
  EXPECT_TRUE(TerrainAssessor(map, VehicleModel{}, with_max_step(0.12)).assess(2, 0, 0).traversable);
  // The standard reasons keep their order ahead of it: a pose off the map's edge is a hole.
  EXPECT_EQ(strict.assess(5.9, 0, 0).reason, TaReason::Hole);
}

TEST(TaCriteria, ThePlannerGoesAroundWhatACallersCriterionRefuses) {
  const auto map = kerb_map();
  PlanRequest req;
  req.start = {-4, 0};
  req.goal = {4, 0};
  req.params = *find_parameter_set("PS3");
  req.seed = 3;
  const PlanResult straight = plan(map, req);
  ASSERT_EQ(straight.outcome, PlanOutcome::Success) << straight.message;
  const TerrainAssessor strict(map, req.vehicle, with_max_step(0.05));
  EXPECT_GE(first_invalid_segment(strict, straight.waypoints, req.options.edge_spacing), 0);  // it crosses the kerb

  req.criteria = std::make_shared<TaCriteria>(with_max_step(0.05));
  const PlanResult around = plan(map, req);
  ASSERT_EQ(around.outcome, PlanOutcome::Success) << around.message;
  EXPECT_EQ(first_invalid_segment(strict, around.waypoints, req.options.edge_spacing), -1);
  EXPECT_GT(around.path_length, straight.path_length + 0.5);
}

// A ramp with 8 cm bumps across it every 0.5 m, and a smooth one, both `deg` steep along x.
std::shared_ptr<const TerrainMap> ramp(double deg, bool bumps) {
  const double slope = std::tan(deg * M_PI / 180);
  return test::heightfield_map(-4, -4, 4, 4, [=](double x, double) {
    const double phase = x / 0.5 - std::floor(x / 0.5);
    return slope * x + (bumps && phase < 0.3 ? 0.08 : 0.0);
  });
}

TEST(TaCriteria, RoughClimbMakesTheSteepestClimbFallWithRoughness) {
  VehicleModel v;
  v.rough_climb_base = 0.7;  // rad on smooth ground
  v.rough_climb_loss = 4.0;  // rad per m: about 0.38 rad over 8 cm bumps
  const TerrainAssessor bumpy(ramp(25, true), v), smooth(ramp(25, false), v), gentle(ramp(15, true), v);
  const Assessment up = bumpy.assess(0.1, 0, 0.0);
  EXPECT_STREQ(ta_reason_name(up.reason), "rough_climb") << up.roughness;
  EXPECT_GT(up.roughness, 0.05);
  EXPECT_LT(up.pose.pitch, -0.38);
  EXPECT_GT(up.pose.pitch, v.pitch_min);  // the pitch limit alone passes it
  EXPECT_TRUE(bumpy.assess(0.1, 0, M_PI).traversable);  // driven down it is no climb
  EXPECT_TRUE(smooth.assess(0.1, 0, 0.0).traversable);  // smooth: 0.7 rad allowed
  EXPECT_TRUE(gentle.assess(0.1, 0, 0.0).traversable);  // 15 deg over the same bumps
  EXPECT_TRUE(TerrainAssessor(ramp(25, true), VehicleModel{}).assess(0.1, 0, 0.0).traversable);  // off by default

  VehicleModel bad = v;
  bad.rough_climb_loss = -1;
  try {
    bad.validate();
    FAIL() << "accepted a negative loss";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "vehicle.rough_climb_loss");
  }
}

// A plane tilted both ways: at heading 0 roll and pitch are each 0.7 of the Husky's limits.
TEST(TaCriteria, TaCostLimitRefusesPosesNearSeveralLimitsAtOnce) {
  VehicleModel v;
  const double roll = 0.7 * v.roll_limit, pitch = 0.7 * v.pitch_max;  // nose down: descending
  const auto map = test::heightfield_map(-4, -4, 4, 4, [=](double x, double y) {
    return -std::tan(pitch) * x + std::tan(roll) * y;
  });
  const Assessment each = TerrainAssessor(map, v).assess(0, 0, 0);
  ASSERT_TRUE(each.traversable) << ta_reason_name(each.reason);  // each limit alone passes it
  EXPECT_NEAR(each.pose.pitch, pitch, 0.02);
  EXPECT_GT(std::abs(each.pose.roll), 0.55 * v.roll_limit);  // a little less than 0.7 on the tilted axis
  const double cost = ta_cost(v, each.pose.roll, each.pose.pitch, each.roughness);
  EXPECT_GT(cost, 0.4);
  v.ta_cost_limit = cost - 0.01;
  const Assessment together = TerrainAssessor(map, v).assess(0, 0, 0);
  EXPECT_STREQ(ta_reason_name(together.reason), "ta_cost");
  EXPECT_NEAR(together.pose.pitch, each.pose.pitch, 1e-12);  // judged on the same fit
  v.ta_cost_limit = cost + 0.01;
  EXPECT_TRUE(TerrainAssessor(map, v).assess(0, 0, 0).traversable);
  // One limit alone as near: a plane tilted only along the heading, at the same pitch.
  v.ta_cost_limit = cost - 0.01;
  const auto one_way = test::heightfield_map(-4, -4, 4, 4, [=](double x, double) { return -std::tan(pitch) * x; });
  EXPECT_TRUE(TerrainAssessor(one_way, v).assess(0, 0, 0).traversable);
  // The same formula TerrainAssessor::ta_cost gives (LTO's and the refinement's cost).
  EXPECT_DOUBLE_EQ(TerrainAssessor(map, VehicleModel{}).ta_cost(each), cost);

  for (double bad : {-0.1, 1.5, std::nan("")}) {
    VehicleModel b;
    b.ta_cost_limit = bad;
    try {
      b.validate();
      ADD_FAILURE() << "accepted ta_cost_limit " << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(e.field(), "vehicle.ta_cost_limit");
    }
  }
}

TEST(TaCriteria, ANullCriterionIsRefusedNamingItsPlace) {
  TaCriteria criteria = standard_ta_criteria();
  criteria.insert(criteria.begin() + 1, nullptr);
  try {
    TerrainAssessor ta(kerb_map(), VehicleModel{}, criteria);
    FAIL() << "accepted a null criterion";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "criteria[1]");
  }
}

}  // namespace
}  // namespace muons
