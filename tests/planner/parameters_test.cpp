#include "muons/parameters.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "muons/error.hpp"

namespace muons {
namespace {

TEST(Parameters, ThePapersTwentySetsAndDoPC) {
  const auto& sets = parameter_sets();
  ASSERT_EQ(sets.size(), 21u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(sets[i].name, "PS" + std::to_string(i + 1));
  for (const auto& s : sets) EXPECT_NO_THROW(s.values.validate()) << s.name;
  const PlannerParameters ps3 = *find_parameter_set("ps3");
  EXPECT_DOUBLE_EQ(ps3.r_exp_birrt, 1.84);
  EXPECT_DOUBLE_EQ(ps3.k, 0.21);
  EXPECT_DOUBLE_EQ(ps3.n_max_avg, 28.40);
  const PlannerParameters ps18 = *find_parameter_set("PS18");
  EXPECT_DOUBLE_EQ(ps18.r_exp_birrt, 0.24);
  EXPECT_DOUBLE_EQ(ps18.n_max_avg, 8.23);
  const PlannerParameters dopc = *find_parameter_set("DoPC");
  EXPECT_DOUBLE_EQ(dopc.r_exp_birrt, 0.6);
  EXPECT_NEAR(dopc.k * 35.0, 3.6, 1e-12);
  EXPECT_DOUBLE_EQ(dopc.r_exp_rrtstar, 1.8);
  EXPECT_DOUBLE_EQ(dopc.delta_min, 0.04);
  EXPECT_FALSE(find_parameter_set("PS21"));
}

TEST(Parameters, InvalidValuesNameTheParameter) {
  const PlannerParameters good = *find_parameter_set("PS3");
  const auto field_of = [](PlannerParameters p) {
    try {
      p.validate();
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("none");
  };
  struct Case {
    double PlannerParameters::*member;
    double value;
    const char* field;
  } cases[] = {{&PlannerParameters::r_exp_birrt, 0, "r_exp_birrt"},  {&PlannerParameters::r_exp_birrt, -1, "r_exp_birrt"},
               {&PlannerParameters::k, 0, "k"},                      {&PlannerParameters::r_exp_rrtstar, -0.1, "r_exp_rrtstar"},
               {&PlannerParameters::alpha, 0, "alpha"},              {&PlannerParameters::alpha, 1.5, "alpha"},
               {&PlannerParameters::n_max_avg, 0, "n_max_avg"},      {&PlannerParameters::delta_max, 0, "delta_max"},
               {&PlannerParameters::delta_min, 0.5, "delta_min"},    {&PlannerParameters::delta_min, 0, "delta_min"},
               {&PlannerParameters::k, NAN, "k"},                    {&PlannerParameters::alpha, NAN, "alpha"},
               {&PlannerParameters::delta_max, INFINITY, "delta_max"}};
  for (const auto& c : cases) {
    PlannerParameters p = good;
    p.*(c.member) = c.value;
    EXPECT_EQ(field_of(p), c.field) << c.field << " = " << c.value;
  }
  PlannerParameters alpha_one = good;
  alpha_one.alpha = 1.0;
  EXPECT_EQ(field_of(alpha_one), "none");
}

}  // namespace
}  // namespace muons
