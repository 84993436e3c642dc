#include "muons/terrain_map.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <random>

#include <tbb/parallel_for.h>

#include "muons/error.hpp"
#include "muons/random.hpp"
#include "muons/surface_caster.hpp"
#include "muons/synthetic_terrain.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

TEST(TerrainMap, EstimatesSpacingAndFindsFlatGroundSmooth) {
  auto map = test::heightfield_map(-5, -5, 5, 5, [](double x, double y) { return 0.3 * x - 0.2 * y; });
  EXPECT_NEAR(map->stats().spacing, 0.1, 0.01);
  std::size_t visited = 0;
  float worst = 0, least_up = 1;
  // Normals point up and away from the slope: n ~ (-0.3, 0.2, 1) normalized.
  const Eigen::Vector3f expect = Eigen::Vector3f(-0.3f, 0.2f, 1.0f).normalized();
  map->for_each_point([&](uint32_t k) {
    ++visited;
    worst = std::max(worst, map->roughness()[k]);
    least_up = std::min(least_up, map->normals()[k].dot(expect));
  });
  EXPECT_EQ(map->stats().points, visited);
  EXPECT_EQ(map->stats().points, map->grid().size());
  EXPECT_EQ(map->stats().isolated_points, 0u);
  EXPECT_LT(worst, 0.01f);  // a plane has no steps along its normal
  EXPECT_GT(least_up, 0.999f);
}

TEST(TerrainMap, RoughnessIsTheLargestStepAlongTheNormal) {
  // A 0.3 m step at x = 0: points near it see both levels.
  auto map = test::heightfield_map(-3, -3, 3, 3, [](double x, double) { return x > 0 ? 0.3 : 0.0; });
  float near_step = 0, far_from_step = 0;
  map->for_each_point([&](uint32_t i) {
    const float x = map->points()[i].x();
    if (std::abs(x) < 0.3f) near_step = std::max(near_step, map->roughness()[i]);
    if (std::abs(x) > 0.5f) far_from_step = std::max(far_from_step, map->roughness()[i]);
  });
  EXPECT_GT(near_step, 0.25f);
  EXPECT_LT(near_step, 0.31f);
  EXPECT_LT(far_from_step, 0.01f);
}

TEST(TerrainMap, EachPointsRoughnessIsOverExactlyItsOwnCylinder) {
  // Rough ground with a step and a deck above part of it: the steps along each point's normal
  // to the neighbours its own cylinder query finds (radius from its local spacing, +/- the
  // half height) span exactly the roughness the map holds, though the map gathers a column's
  // neighbours at once.
  PointList pts = synthetic::sample_heightfield(-8, -8, 8, 8, 0.1, [](double x, double y) {
    return 0.05 * std::sin(3 * x) * std::cos(2 * y) + (x > 2 ? 0.2 : 0.0);
  }, 7);
  const PointList deck = synthetic::sample_heightfield(-2, -8, 2, 8, 0.1, [](double, double) { return 1.5; }, 8);
  pts.insert(pts.end(), deck.begin(), deck.end());
  const MapOptions opt;
  const auto map = TerrainMap::build(pts, opt);
  std::size_t checked = 0;
  map->for_each_point([&](uint32_t k) {
    if (k % 19) return;
    const Point& p = map->points()[k];
    const float r = std::max(opt.roughness_radius, opt.density_radius_factor * map->spacing_at(p.x(), p.y()));
    if (r > 2 * opt.roughness_radius) return;  // widened (the map's edge reads sparse): steps from a surface, not the plane
    const Point& n = map->normals()[k];
    float lo = 0, hi = 0;
    map->grid().for_each_in_cylinder(p, r, opt.roughness_half_height, [&](uint32_t q) {
      const float s = n.dot(map->points()[q] - p);
      lo = std::min(lo, s), hi = std::max(hi, s);
    });
    ASSERT_EQ(map->roughness()[k], hi - lo) << p.transpose();
    ++checked;
  });
  EXPECT_GT(checked, 1000u);
}

// Maps built from the same points in two orders, compared bit for bit.
void expect_order_free(PointList pts, bool thinned) {
  const auto a = TerrainMap::build(pts);
  std::mt19937 rng(7);
  std::shuffle(pts.begin(), pts.end(), rng);
  const auto b = TerrainMap::build(pts);
  EXPECT_EQ(a->stats().thinned > 0, thinned);
  EXPECT_EQ(a->stats().thinned, b->stats().thinned);
  EXPECT_EQ(a->stats().outliers_removed, b->stats().outliers_removed);
  ASSERT_EQ(a->points().size(), b->points().size());
  const auto same = [](const auto& x, const auto& y) { return std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0; };
  EXPECT_TRUE(same(a->points(), b->points())) << "points";
  EXPECT_TRUE(same(a->normals(), b->normals())) << "normals";
  EXPECT_TRUE(same(a->roughness(), b->roughness())) << "roughness";
  EXPECT_EQ(a->stats().spacing, b->stats().spacing);
}

TEST(TerrainMap, AMapDependsOnItsPointsNotTheirOrder) {
  // Flat ground at z = 0 (every column's points tie in z), a step, and stray returns.
  PointList pts = synthetic::sample_heightfield(-10, -10, 10, 10, 0.1, [](double x, double) { return x > 3 ? 0.3 : 0.0; });
  for (int k = 0; k < 10; ++k) pts.emplace_back(-8.0f + 1.5f * k, 2.0f, 3.0f);
  expect_order_free(pts, false);
}

TEST(TerrainMap, AThinnedMapDependsOnItsPointsNotTheirOrder) {
  // A terrestrial scan's dense spot by its tripod: thinned, one point kept per 2 cm cube.
  PointList pts = synthetic::sample_heightfield(-10, -10, 10, 10, 0.1, [](double, double) { return 0.0; });
  const PointList spot = synthetic::sample_heightfield(-1, -1, 1, 1, 0.005, [](double x, double y) { return 0.05 * (x + y); }, 3);
  pts.insert(pts.end(), spot.begin(), spot.end());
  expect_order_free(pts, true);
}

TEST(TerrainMap, RefusesTooFewOrNonFinitePoints) {
  PointList few(10, Point(0, 0, 0));
  EXPECT_THROW(TerrainMap::build(few), InputError);
  try {
    TerrainMap::build(few);
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "points");
    EXPECT_NE(std::string(e.what()).find("too few points: 10"), std::string::npos);
  }
  PointList bad = synthetic::sample_heightfield(0, 0, 2, 2, 0.1, [](double, double) { return 0.0; });
  bad[5].y() = NAN;
  EXPECT_THROW(TerrainMap::build(bad), InputError);
}

std::string error_of(const PointList& pts) {
  try {
    TerrainMap::build(PointList(pts));
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "points");
    return e.what();
  }
  return "";
}

TEST(TerrainMap, RefusesMapsThatMakeNoSense) {
  EXPECT_NE(error_of(PointList(5000, Point(3, 4, 5))).find("at one spot"), std::string::npos);
  PointList line;
  for (int i = 0; i < 5000; ++i) line.emplace_back(0.01f * i, 0.5f * 0.01f * i, 0.0f);
  EXPECT_NE(error_of(line).find("on a line"), std::string::npos) << error_of(line);
  PointList field = synthetic::sample_heightfield(-10, -10, 10, 10, 0.1, [](double, double) { return 0.0; });
  PointList far = field;
  far.emplace_back(1e30f, 0.0f, 0.0f);
  EXPECT_NE(error_of(far).find("more than the 100000 m limit"), std::string::npos) << error_of(far);
  PointList utm = field;  // float32 UTM coordinates: 0.5 m steps at y ~ 5e6
  for (Point& p : utm) p += Point(512000, 5376000, 0);
  EXPECT_NE(error_of(utm).find("subtract an offset"), std::string::npos) << error_of(utm);
  // A strip 2 m wide is a map (a track); so is the field itself.
  PointList strip = synthetic::sample_heightfield(0, 0, 40, 2, 0.1, [](double, double) { return 0.0; });
  EXPECT_EQ(error_of(strip), "");
  EXPECT_EQ(error_of(field), "");
}

// A flat ground at z = 0 and a 4 m wide deck at z = 3 over it (a bridge).
std::shared_ptr<const TerrainMap> bridge_map() {
  PointList pts = synthetic::sample_heightfield(-10, -10, 10, 10, 0.1, [](double, double) { return 0.0; });
  PointList deck = synthetic::sample_heightfield(-2, -10, 2, 10, 0.1, [](double, double) { return 3.0; }, 2);
  pts.insert(pts.end(), deck.begin(), deck.end());
  return TerrainMap::build(pts);
}

TEST(TerrainMap, RayCastsFindEachLevelOfAMultiLevelMap) {
  auto map = bridge_map();
  ASSERT_TRUE(map->surface_z(0, 0));
  EXPECT_NEAR(*map->surface_z(0, 0), 3.0, 1e-4);       // from above: the deck
  EXPECT_NEAR(*map->surface_z(0, 0, 1.0), 0.0, 1e-4);  // from under the deck: the ground
  EXPECT_NEAR(*map->surface_z(5, 0), 0.0, 1e-4);
  EXPECT_FALSE(map->surface_z(11, 0));  // off the map
}

TEST(TerrainMap, ACastBuildsOnlyTheTilesItNeedsAndFindsWhatEveryTileWouldGive) {
  // 100 m at 0.1 m: 7 x 7 of Embree's 16 m tiles, none built until a cast needs it.
  synthetic::RoughTerrainOptions o;
  o.size = 100;
  o.seed = 4;
  const PointList pts = synthetic::rough_terrain(o);
  const auto cold = TerrainMap::build(PointList(pts));
  const SurfaceCaster& c = cold->caster();
  const std::size_t tiles = static_cast<std::size_t>(c.tiles_x()) * c.tiles_y();
  ASSERT_GE(tiles, 36u);
  EXPECT_EQ(c.tiles_ready(), 0u);
  ASSERT_TRUE(cold->surface_z(1.0, 1.0));  // one cast: its tile and at most the three around a corner
  EXPECT_GE(c.tiles_ready(), 1u);
  EXPECT_LE(c.tiles_ready(), 4u);
  EXPECT_EQ(c.tiles_built_on_cast(), c.tiles_ready());
  const auto warm = TerrainMap::build(PointList(pts));
  warm->caster().build_all();
  EXPECT_EQ(warm->caster().tiles_ready(), tiles);
  // Casts from many threads at once on the cold map, many needing a tile not yet built, give
  // the bits one thread gives on the map with every tile built.
  std::vector<double> x(40000), y(40000);
  Rng rng(9);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] = rng.uniform(-52, 52), y[k] = rng.uniform(-52, 52);
  std::vector<std::optional<double>> got(x.size());
  tbb::parallel_for(std::size_t{0}, x.size(), [&](std::size_t k) { got[k] = cold->surface_z(x[k], y[k]); });
  int differ = 0, hits = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    const auto want = warm->surface_z(x[k], y[k]);
    differ += got[k] != want;
    hits += want.has_value();
  }
  EXPECT_EQ(differ, 0);
  EXPECT_GT(hits, 30000);
  EXPECT_EQ(c.tiles_ready(), tiles);
}

TEST(TerrainMap, RayCastsFindGroundUnderDiscsWiderThanTheirHeightAboveIt) {
  // Embree skips a disc nearer the ray's origin than twice its radius: on level 2 m posts
  // (2 m discs) a cast from 1 m above found nothing at a third of the places.
  for (const double post : {2.0, 3.0}) {
    const auto map =
        TerrainMap::build(synthetic::sample_heightfield(-30, -30, 30, 30, post, [](double, double) { return 5.0; }, 1, 0.0));
    int missed = 0, near_missed = 0;
    for (double x = -25; x <= 25; x += 0.37)
      for (double y = -25; y <= 25; y += 0.41) {
        missed += !map->surface_z(x, y);
        const auto z = map->caster().surface_below(x, y, 5.5, 2.0);  // from 0.5 m above
        near_missed += !z;
        if (z) {
          EXPECT_NEAR(*z, 5.0, 1e-5);
        }
      }
    EXPECT_EQ(missed, 0) << post << " m posts";
    EXPECT_EQ(near_missed, 0) << post << " m posts";
    EXPECT_FALSE(map->caster().surface_below(0, 0, 4.9, 2.0)) << "nothing above the ground counts";
  }
}

TEST(TerrainMap, ProfileFollowsOneLevelAndShowsHoles) {
  // A ramp rising 0.5 m per m in x, with a 1 m wide gap at x in [1, 2].
  PointList pts = synthetic::sample_heightfield(-3, -1, 4, 1, 0.1, [](double x, double) { return 0.5 * x; });
  pts.erase(std::remove_if(pts.begin(), pts.end(), [](const Point& p) { return p.x() > 1.0f && p.x() < 2.0f; }),
            pts.end());
  auto map = TerrainMap::build(pts);
  const auto prof = map->profile(-2, 0, 3, 0, 0.25, 0.3);  // the ramp rises 0.125 m per step
  ASSERT_EQ(prof.size(), 21u);
  int holes = 0;
  for (const auto& s : prof) {
    if (s.x > 1.15 && s.x < 1.85) {
      EXPECT_FALSE(s.z) << "x=" << s.x;
      ++holes;
    } else if (s.x < 0.9 || s.x > 2.1) {
      ASSERT_TRUE(s.z) << "x=" << s.x;
      EXPECT_NEAR(*s.z, 0.5 * s.x, 0.06);
    }
  }
  EXPECT_GE(holes, 2);
}

}  // namespace
}  // namespace muons
