#include "missions.hpp"

#include <gtest/gtest.h>

#include "muons/error.hpp"

namespace muons::sim {
namespace {

TEST(Missions, ObeyTheirConstraintsAreSpreadAndAreReproducible) {
  for (const auto& name : terrain_preset_names()) {
    const Heightmap h = generate_terrain(terrain_preset(name));
    MissionOptions o;
    o.seed = 11;
    o.count = 12;
    const auto a = random_missions(h, o).missions, b = random_missions(h, o).missions;
    ASSERT_EQ(a.size(), 12u);
    const auto cls = classify(h, o.classes);
    for (std::size_t i = 0; i < a.size(); ++i) {
      const Mission& m = a[i];
      EXPECT_EQ(m.index, static_cast<int>(i) + 1);
      EXPECT_NEAR(m.distance(), 35.0, 1e-9);
      for (double v : {m.sx, m.sy, m.gx, m.gy}) {
        EXPECT_GE(v, -50.0 + 5.0);
        EXPECT_LE(v, 50.0 - 5.0);
      }
      EXPECT_TRUE(area_is(h, cls, m.sx, m.sy, o.clear_radius, TerrainClass::Low)) << name << " start " << i;
      EXPECT_TRUE(area_is(h, cls, m.gx, m.gy, o.clear_radius, TerrainClass::Semi)) << name << " goal " << i;
      for (std::size_t k = 0; k < i; ++k) {  // no two starts, and no two goals, within 10 m
        EXPECT_GE(std::hypot(m.sx - a[k].sx, m.sy - a[k].sy), o.min_separation) << name << " M" << i + 1 << " M" << k + 1;
        EXPECT_GE(std::hypot(m.gx - a[k].gx, m.gy - a[k].gy), o.min_separation) << name << " M" << i + 1 << " M" << k + 1;
      }
      EXPECT_EQ(m.sx, b[i].sx);
      EXPECT_EQ(m.gy, b[i].gy);
    }
    o.seed = 12;
    EXPECT_NE(random_missions(h, o).missions[0].sx, a[0].sx);
  }
}

TEST(Missions, AcceptSeesEveryCandidateAndRefusalsAreCounted) {
  const Heightmap h = generate_terrain(terrain_preset("T2"));
  MissionOptions o;
  o.count = 6;
  // Only missions heading east are "joined"; every other candidate that passed the rules is counted.
  const MissionDraw d = random_missions(h, o, [](Mission& m) {
    m.reference_length = m.distance() + 1;
    return m.gx > m.sx;
  });
  ASSERT_EQ(d.missions.size(), 6u);
  for (const Mission& m : d.missions) {
    EXPECT_GT(m.gx, m.sx);
    EXPECT_DOUBLE_EQ(m.reference_length, m.distance() + 1);
  }
  EXPECT_GT(d.refused, 0);
  EXPECT_EQ(d.candidates, d.off_map + d.class_refused + d.too_close + d.refused + 6);
  EXPECT_GT(mission_coverage(h, d.missions, o.classes), 0.0);
}

TEST(Missions, RefuseWhatCannotFitAndSayWhy) {
  const Heightmap h = generate_terrain(terrain_preset("T1"));
  MissionOptions o;
  o.distance = 200;
  EXPECT_THROW(random_missions(h, o), InputError);
  o = {};
  o.count = 0;
  EXPECT_THROW(random_missions(h, o), InputError);
  o = {};
  o.min_separation = -1;
  EXPECT_THROW(random_missions(h, o), InputError);
  o = {};
  o.count = 200;  // 200 starts 30 m apart do not fit on 100 m
  o.min_separation = 30;
  try {
    random_missions(h, o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "missions");
    EXPECT_NE(std::string(e.what()).find("within 30.0 m of another start or goal"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace muons::sim
