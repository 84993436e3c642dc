#include "missions.hpp"

#include <gtest/gtest.h>

#include "muons/error.hpp"

namespace muons::sim {
namespace {

TEST(Missions, ObeyTheirConstraintsAndAreReproducible) {
  for (const auto& name : terrain_preset_names()) {
    const Heightmap h = generate_terrain(terrain_preset(name));
    MissionOptions o;
    o.seed = 11;
    const auto a = random_missions(h, o), b = random_missions(h, o);
    ASSERT_EQ(a.size(), 5u);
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
      EXPECT_EQ(m.sx, b[i].sx);
      EXPECT_EQ(m.gy, b[i].gy);
    }
    o.seed = 12;
    EXPECT_NE(random_missions(h, o)[0].sx, a[0].sx);
  }
}

TEST(Missions, RefuseWhatCannotFit) {
  const Heightmap h = generate_terrain(terrain_preset("T1"));
  MissionOptions o;
  o.distance = 200;
  EXPECT_THROW(random_missions(h, o), InputError);
  o = {};
  o.count = 0;
  EXPECT_THROW(random_missions(h, o), InputError);
}

}  // namespace
}  // namespace muons::sim
