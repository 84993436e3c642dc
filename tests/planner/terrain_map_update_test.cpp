// TerrainMap::update: a map after an edit, redone only where the edit reached, is the map a
// whole build of the same points gives, bit for bit (points, normals, roughness, spacing, casts,
// plans), whatever the edit: a scan added (denser than the map, beyond its edge, with stray
// returns), regions removed, updates chained; and where the layout moves it is built whole.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "muons/map_edit.hpp"
#include "muons/planner.hpp"
#include "muons/random.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/terrain_map.hpp"
#include "muons/vehicle_profile.hpp"
#include "same_map.hpp"

namespace muons {
namespace {

using test::expect_same_map;
using test::same_bits;

PointList base_points(double size = 60, double spacing = 0.1) {
  synthetic::RoughTerrainOptions o;
  o.size = size;
  o.spacing = spacing;
  o.seed = 3;
  o.keep_clear = {{-20, -20}, {20, 20}};
  PointList pts = synthetic::rough_terrain(o);
  const auto height = synthetic::rough_terrain_height(o);
  // A few stray returns (dust above the ground), so the map has outliers to begin with.
  Rng rng(11);
  for (int k = 0; k < 20; ++k) {
    const float x = static_cast<float>(rng.uniform(-25, 25)), y = static_cast<float>(rng.uniform(-25, 25));
    pts.emplace_back(x, y, static_cast<float>(height(x, y) + 2.5));
  }
  return pts;
}

// A scan of the ground: points every `spacing` m over a square, on the terrain, jittered.
PointList scan(double cx, double cy, double half, double spacing, uint64_t seed, double size = 60) {
  synthetic::RoughTerrainOptions o;
  o.size = size;
  o.seed = 3;
  o.keep_clear = {{-20, -20}, {20, 20}};
  const auto h = synthetic::rough_terrain_height(o);
  return synthetic::sample_heightfield(cx - half, cy - half, cx + half, cy + half, spacing, h, seed, 0.4);
}

EditRegion box(double x0, double y0, double x1, double y1) { return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, {}, {}}; }

PointList sorted(PointList p) {
  std::sort(p.begin(), p.end(), ColumnGrid::below);
  return p;
}

// An edit applied to the flat list (upload order) and to the squares the server holds between
// updates (another order): the same points, and what the update needs to know was removed.
struct Edited {
  PointList flat, removed;
  PointTiles tiles;
};
Edited edit_both(const PointList& raw, const MapEdit& edit) {
  Edited out;
  out.flat = apply_edit(raw, edit);
  out.tiles = apply_edit(PointTiles(raw), edit, nullptr, &out.removed);
  EXPECT_EQ(out.tiles.size(), out.flat.size());
  EXPECT_TRUE(sorted(out.tiles.flatten()) == sorted(out.flat)) << "the squares hold the flat list's points";
  return out;
}

// Applies the edit to `raw` both ways; returns the map updated from the squares (and checks it
// against a whole build of the flat list).
std::shared_ptr<const TerrainMap> check_update(const TerrainMap& before, PointList& raw, const MapEdit& edit,
                                               bool expect_incremental = true) {
  Edited next = edit_both(raw, edit);
  const auto updated = TerrainMap::update(before, next.tiles, next.removed, edit.add);
  const auto whole = TerrainMap::build(next.flat);
  EXPECT_EQ(updated->stats().incremental, expect_incremental) << updated->stats().rebuilt_whole_because;
  expect_same_map(*updated, *whole);
  if (expect_incremental) {
    EXPECT_LT(updated->stats().recomputed_points, whole->points().size() / 2);
  }
  raw = std::move(next.flat);
  return updated;
}

class TerrainMapUpdate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    raw_ = new PointList(base_points());
    map_ = new std::shared_ptr<const TerrainMap>(TerrainMap::build(*raw_));
    (*map_)->caster().build_all();  // as after plans everywhere: an update builds again what it changed
  }
  static void TearDownTestSuite() {
    delete raw_;
    delete map_;
  }
  static PointList* raw_;
  static std::shared_ptr<const TerrainMap>* map_;
};
PointList* TerrainMapUpdate::raw_ = nullptr;
std::shared_ptr<const TerrainMap>* TerrainMapUpdate::map_ = nullptr;

TEST_F(TerrainMapUpdate, BaseMapHasOutliersSoTheyAreTested) { EXPECT_GT((*map_)->stats().outliers_removed, 0u); }

TEST_F(TerrainMapUpdate, ADenserScanWithItsSensorOriginIsTheWholeBuildsMap) {
  PointList raw = *raw_;
  MapEdit e;
  // Twice as dense as the map (the spacing changes there), inside one 32 m tile of the four.
  e.add = scan(14, -14, 4, 0.05, 21);
  e.sensor_origin = Eigen::Vector3d(14, -14, 20);
  const auto m = check_update(**map_, raw, e);
  EXPECT_GT(m->stats().recomputed_points, e.add.size());
  // Embree's 16 m tiles from x, y = -30: the scan and its rim, x in [9, 19] and y in [-19, -9],
  // straddle x = 18 and y = -14, so 4 of the 16 are built anew.
  EXPECT_EQ(m->caster().tiles_x() * m->caster().tiles_y(), 16);
  EXPECT_EQ(m->stats().tiles_built, 4u);
  EXPECT_EQ(m->caster().tiles_ready(), 16u);  // the other 12 the version before's
  EXPECT_EQ(m->stats().tiles_shared, 3u);  // the other three tiles: the same pages, not copies
}

TEST_F(TerrainMapUpdate, TilesNoCastNeededStayUnbuiltAcrossAnUpdate) {
  PointList raw = *raw_;
  const auto before = TerrainMap::build(raw);
  ASSERT_TRUE(before->surface_z(-25, -25));  // a corner's tile built, the scan's far from it
  const std::size_t ready = before->caster().tiles_ready();
  MapEdit e;
  e.add = scan(14, -14, 4, 0.05, 21);
  const auto m = check_update(*before, raw, e);  // then casts everywhere on the new version
  EXPECT_EQ(m->stats().tiles_built, 0u);
  EXPECT_EQ(m->caster().tiles_built_on_cast(), 16u - ready);  // the corner's is the version before's
}

TEST_F(TerrainMapUpdate, AnUpdateOutlivesTheVersionBeforeWhosePagesItShares) {
  PointList raw = *raw_;
  auto before = TerrainMap::build(raw);
  MapEdit e;
  e.remove = {box(-30, -30, -26, -26)};
  const Edited next = edit_both(raw, e);
  auto updated = TerrainMap::update(*before, next.tiles, next.removed, e.add);
  ASSERT_TRUE(updated->stats().incremental) << updated->stats().rebuilt_whole_because;
  EXPECT_GT(updated->stats().tiles_shared, 0u);
  before.reset();  // its pages stay as long as a version maps them
  expect_same_map(*updated, *TerrainMap::build(next.flat));
}

TEST_F(TerrainMapUpdate, RemovedBoxesAndPolygonsWithHeightsAreTheWholeBuildsMap) {
  PointList raw = *raw_;
  MapEdit e;
  e.remove.push_back(box(-10, -10, 0, 0));
  e.remove.push_back({{{10, 10}, {18, 11}, {12, 19}}, -100.0, 0.5});
  check_update(**map_, raw, e);
}

TEST_F(TerrainMapUpdate, APileDumpedWhereTheGroundWasChangesNeighboursButNotTheSpacing) {
  // The same points raised by 40 cm, off the columns' sides: the density cells keep their
  // counts, so only the neighbourhoods' reach says which normals change around the pile.
  PointList raw = *raw_;
  MapEdit e;
  e.remove.push_back(box(-7.13, 4.07, -3.11, 8.09));
  for (const Point& p : raw)
    if (region_contains(e.remove[0], p.x(), p.y(), p.z())) e.add.emplace_back(p.x(), p.y(), p.z() + 0.4f);
  const auto m = check_update(**map_, raw, e);
  EXPECT_GT(m->stats().recomputed_points, e.add.size() + 1000);
}

TEST_F(TerrainMapUpdate, ScansBeyondTheFarEdgesAndStrayReturnsAreTheWholeBuildsMap) {
  PointList raw = *raw_;
  MapEdit e;
  e.add = scan(31, 31, 3, 0.1, 22, 80);  // past x = 30 and y = 30: the grid grows
  for (int k = 0; k < 5; ++k) e.add.emplace_back(2.0f * k, 3.0f, 40.0f);  // strays high above
  check_update(**map_, raw, e);
}

TEST_F(TerrainMapUpdate, AStripRemovedAlongTheFarEdgesShrinksTheGridAndIsTheWholeBuildsMap) {
  PointList raw = *raw_;
  MapEdit e;
  e.remove.push_back(box(28, -40, 40, 40));  // every point past x = 28, and past y = 27
  e.remove.push_back(box(-40, 27, 40, 40));
  check_update(**map_, raw, e);
}

TEST_F(TerrainMapUpdate, ChainedUpdatesStayTheWholeBuildsMap) {
  PointList raw = *raw_;
  std::shared_ptr<const TerrainMap> m = *map_;
  Rng rng(9);
  for (int step = 0; step < 4; ++step) {
    MapEdit e;
    const double x = rng.uniform(-20, 20), y = rng.uniform(-20, 20);
    if (step % 2) e.remove.push_back(box(x - 2, y - 2, x + 2, y + 2));
    e.add = scan(x, y, 2.5, 0.08, 30 + step);
    m = check_update(*m, raw, e);
  }
}

TEST_F(TerrainMapUpdate, PlansOnTheUpdatedMapEqualPlansOnTheWholeBuild) {
  PointList raw = *raw_;
  MapEdit e;
  e.remove.push_back(box(-2, -2, 2, 2));
  e.add = scan(-5, 5, 3, 0.07, 40);
  const Edited next = edit_both(raw, e);
  const auto updated = TerrainMap::update(**map_, next.tiles, next.removed, e.add);
  const auto whole = TerrainMap::build(next.flat);
  ASSERT_TRUE(updated->stats().incremental);
  for (int seed = 1; seed <= 3; ++seed) {
    PlanRequest r;
    find_builtin_profile("husky")->apply_to(r);
    r.params = *find_parameter_set("PS3");
    r.seed = static_cast<uint64_t>(seed);
    r.start = {-20, -20};
    r.goal = {20, 20};
    const PlanResult a = plan(updated, r), b = plan(whole, r);
    EXPECT_EQ(a.outcome, b.outcome);
    ASSERT_EQ(a.waypoints.size(), b.waypoints.size());
    for (std::size_t k = 0; k < a.waypoints.size(); ++k) {
      EXPECT_EQ(a.waypoints[k].x, b.waypoints[k].x);
      EXPECT_EQ(a.waypoints[k].y, b.waypoints[k].y);
      EXPECT_EQ(a.waypoints[k].z, b.waypoints[k].z);
    }
  }
}

TEST_F(TerrainMapUpdate, PointsWestOfTheMapMoveItsLayoutAndBuildItWhole) {
  PointList raw = *raw_;
  MapEdit e;
  e.add = scan(-31, 0, 2, 0.1, 50, 80);  // past x = -30: the least x moves
  const auto m = check_update(**map_, raw, e, false);
  EXPECT_NE(m->stats().rebuilt_whole_because.find("least x"), std::string::npos) << m->stats().rebuilt_whole_because;
}

TEST(TerrainMapUpdateRandom, RandomEditsInAChainAreTheWholeBuildsMapEveryTime) {
  // Random boxes and polygons (some with heights), scans of random density anywhere (past the
  // edges too), stray returns and sensor origins: 12 edits in a chain, each checked.
  PointList raw = base_points(30, 0.1);
  std::shared_ptr<const TerrainMap> m = TerrainMap::build(raw);
  Rng rng(2026);
  int incremental = 0;
  for (int step = 0; step < 12; ++step) {
    MapEdit e;
    const int regions = static_cast<int>(rng.index(3));
    for (int k = 0; k < regions; ++k) {
      const double x = rng.uniform(-16, 16), y = rng.uniform(-16, 16), w = rng.uniform(0.3, 6), h = rng.uniform(0.3, 6);
      EditRegion r = rng.uniform() < 0.5 ? box(x, y, x + w, y + h) : EditRegion{{{x, y}, {x + w, y + 0.3 * h}, {x + 0.4 * w, y + h}}, {}, {}};
      if (rng.uniform() < 0.3) r.z_min = rng.uniform(-1, 1);
      e.remove.push_back(r);
    }
    if (regions == 0 || rng.uniform() < 0.6) {
      const double x = rng.uniform(-14, 16), y = rng.uniform(-14, 16);
      e.add = scan(x, y, rng.uniform(0.5, 3), rng.uniform(0.04, 0.2), 100 + step, 30);
      for (int k = 0; k < static_cast<int>(rng.index(4)); ++k)
        e.add.emplace_back(static_cast<float>(x + rng.uniform(-2, 2)), static_cast<float>(y + rng.uniform(-2, 2)), 30.0f);
      if (rng.uniform() < 0.4) e.sensor_origin = Eigen::Vector3d(x, y, 15);
    }
    SCOPED_TRACE("edit " + std::to_string(step));
    Edited next = edit_both(raw, e);
    auto updated = TerrainMap::update(*m, next.tiles, next.removed, e.add);
    expect_same_map(*updated, *TerrainMap::build(next.flat));
    incremental += updated->stats().incremental;
    raw = std::move(next.flat);
    m = std::move(updated);
  }
  EXPECT_GE(incremental, 6) << "most random edits keep the layout";
}

TEST(TerrainMapUpdateSparse, ADtmWithABoxRemovedIsTheWholeBuildsMap) {
  PointList raw = base_points(200, 1.0);  // 1 m posts: widened, curved neighbourhoods
  const auto before = TerrainMap::build(raw);
  MapEdit e;
  e.remove.push_back(box(-30, -30, -20, -20));
  e.add = scan(40, 40, 10, 1.0, 60, 200);
  check_update(*before, raw, e);
}

}  // namespace
}  // namespace muons
