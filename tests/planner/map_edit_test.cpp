// Map edits: regions removed, scans added, and the space a scan's beams passed through cleared.
#include "muons/map_edit.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <tuple>

#include "muons/error.hpp"
#include "muons/synthetic_terrain.hpp"

namespace muons {
namespace {

EditRegion box(double x0, double y0, double x1, double y1) { return {{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}}, {}, {}}; }

std::string field_of(const MapEdit& e) {
  try {
    validate_edit(e);
  } catch (const InputError& err) {
    return err.field();
  }
  return "";
}

TEST(MapEdit, RemovesExactlyThePointsInsideEachRegionAndKeepsTheOrderOfTheRest) {
  const PointList flat = synthetic::sample_heightfield(-5, -5, 5, 5, 0.1, [](double, double) { return 0.0; });
  MapEdit e;
  e.remove.push_back(box(-1, -1, 1, 1));
  // A triangle elsewhere, only between z -0.5 and 0.5 (the ground is at 0: inside).
  e.remove.push_back({{{2, 2}, {4, 2}, {2, 4}}, -0.5, 0.5});
  EditReport rep;
  const PointList out = apply_edit(flat, e, &rep);
  std::size_t expected = 0;
  PointList kept;
  for (const Point& p : flat) {
    const bool in_box = std::abs(p.x()) <= 1 && std::abs(p.y()) <= 1;
    const bool in_tri = p.x() >= 2 && p.y() >= 2 && p.x() + p.y() <= 6;
    if (in_box || in_tri) {
      ++expected;
      continue;
    }
    kept.push_back(p);
  }
  ASSERT_GT(expected, 300u);
  // Points on a border count as inside; float rounding puts a few of the grid's points on
  // either side of an edge, so compare up to the points that lie on an edge.
  EXPECT_NEAR(static_cast<double>(rep.removed_in_regions), static_cast<double>(expected), 60.0);
  EXPECT_EQ(out.size() + rep.removed_in_regions, flat.size());
  for (const Point& p : out) {
    EXPECT_FALSE(std::abs(p.x()) < 0.99 && std::abs(p.y()) < 0.99) << p.transpose();
    EXPECT_FALSE(p.x() > 2.01 && p.y() > 2.01 && p.x() + p.y() < 5.99) << p.transpose();
  }
  // The order of the points kept is theirs.
  std::size_t j = 0;
  for (const Point& p : flat)
    if (j < out.size() && p == out[j]) ++j;
  EXPECT_EQ(j, out.size());
}

TEST(MapEdit, AZRangeRemovesAPileButNotTheGroundUnderIt) {
  PointList pts = synthetic::sample_heightfield(-3, -3, 3, 3, 0.1, [](double, double) { return 0.0; });
  const std::size_t ground = pts.size();
  for (double x = -0.5; x <= 0.5; x += 0.1)
    for (double y = -0.5; y <= 0.5; y += 0.1) pts.push_back(Point(x, y, 0.8f));  // a pile's top
  MapEdit e;
  EditRegion r = box(-1, -1, 1, 1);
  r.z_min = 0.2;
  e.remove.push_back(r);
  const PointList out = apply_edit(pts, e);
  EXPECT_EQ(out.size(), ground);
  for (const Point& p : out) EXPECT_LT(p.z(), 0.2f);
}

TEST(MapEdit, AScanWithItsOriginClearsWhatItsBeamsPassedThrough) {
  // Old map: flat ground and a 1 m wall at x = 5 (a gate, now open). The new scan from
  // (0, 0, 1) sees the ground beyond the gate, its beams passing where the wall stood.
  PointList old = synthetic::sample_heightfield(-2, -3, 12, 3, 0.1, [](double, double) { return 0.0; });
  std::size_t wall = 0;
  for (double y = -1; y <= 1; y += 0.05)
    for (double z = 0.05; z <= 1.0; z += 0.05, ++wall) old.push_back(Point(5, static_cast<float>(y), static_cast<float>(z)));
  MapEdit e;
  e.sensor_origin = Eigen::Vector3d(0, 0, 1);
  // Beams to the ground from x = 6 to 12 m: they cross x = 5 between 0.17 and 0.58 m high.
  for (double x = 6; x <= 12; x += 0.05)
    for (double y = -1.2; y <= 1.2; y += 0.02) e.add.push_back(Point(static_cast<float>(x), static_cast<float>(y), 0.0f));
  EditReport rep;
  const PointList out = apply_edit(old, e, &rep);
  std::size_t wall_left = 0, low_wall = 0;
  const std::size_t old_kept = out.size() - e.add.size();  // the scan comes last
  for (std::size_t k = 0; k < old_kept; ++k) {
    const Point& p = out[k];
    if (std::abs(p.x() - 5) < 1e-4 && p.z() > 0.02) {
      ++wall_left;
      // Where the beams crossed the wall: 0.17-0.58 m high, |y| up to 0.5-1.0 m with height.
      if (p.z() > 0.2 && p.z() < 0.55 && std::abs(p.y()) < 0.45) ++low_wall;
    }
  }
  EXPECT_GT(rep.cleared_by_beams, 100u);
  EXPECT_EQ(low_wall, 0u) << "wall points the beams passed through remain";
  EXPECT_GT(wall_left, 0u) << "the wall above the beams was seen by none and stays";
  EXPECT_EQ(rep.added, e.add.size());
  // Ground the beams end on or pass high above stays, but for where they graze it near their end.
  std::size_t ground_before_5 = 0;
  for (const Point& p : out)
    if (p.z() == 0 && p.x() < 4) ++ground_before_5;
  std::size_t ground_before_5_old = 0;
  for (const Point& p : old)
    if (p.z() == 0 && p.x() < 4) ++ground_before_5_old;
  EXPECT_EQ(ground_before_5, ground_before_5_old);
}

TEST(MapEdit, ABeamGrazingTheGroundLeavesIt) {
  // A lidar 0.7 m up on a vehicle: its beams to the ground 10-20 m away pass within 5 cm over
  // the ground for the last 7 % of their length, more than the 0.5 m kept before their end.
  // Those ground points are under the beam, not in its way: none may be cleared.
  const PointList old = synthetic::sample_heightfield(0, -1, 20, 1, 0.1, [](double, double) { return 0.0; });
  MapEdit e;
  e.sensor_origin = Eigen::Vector3d(0, 0, 0.7);
  for (double x = 10; x <= 20; x += 0.1) e.add.push_back(Point(static_cast<float>(x), 0.0f, 0.0f));
  EditReport rep;
  const PointList out = apply_edit(old, e, &rep);
  EXPECT_EQ(rep.cleared_by_beams, 0u);
  EXPECT_EQ(out.size(), old.size() + e.add.size());
  // The same beams do clear a point they pass under: a stale pile 4 cm above the ground.
  PointList with_pile = old;
  with_pile.push_back(Point(18.8f, 0.0f, 0.04f));
  EXPECT_EQ(apply_edit(with_pile, e, &rep).size(), old.size() + e.add.size());
  EXPECT_EQ(rep.cleared_by_beams, 1u);
}

TEST(MapEdit, BadEditsNameTheFieldAndTheProblem) {
  MapEdit none;
  EXPECT_EQ(field_of(none), "update");
  MapEdit two;
  two.remove.push_back({{{0, 0}, {1, 1}}, {}, {}});
  EXPECT_EQ(field_of(two), "remove[0].polygon");
  MapEdit flat;
  flat.remove.push_back(box(0, 0, 1, 1));
  flat.remove.push_back({{{0, 0}, {1, 1}, {2, 2}}, {}, {}});  // on one line
  EXPECT_EQ(field_of(flat), "remove[1].polygon");
  MapEdit nan;
  nan.remove.push_back(box(0, 0, std::nan(""), 1));
  EXPECT_EQ(field_of(nan), "remove[0].polygon");
  MapEdit z;
  EditRegion r = box(0, 0, 1, 1);
  r.z_min = 2;
  r.z_max = 1;
  z.remove.push_back(r);
  EXPECT_EQ(field_of(z), "remove[0].z");
  MapEdit bad_point;
  bad_point.add.push_back(Point(0, std::nanf(""), 0));
  EXPECT_EQ(field_of(bad_point), "add");
  MapEdit origin_alone;
  origin_alone.remove.push_back(box(0, 0, 1, 1));
  origin_alone.sensor_origin = Eigen::Vector3d(0, 0, 1);
  EXPECT_EQ(field_of(origin_alone), "sensor_origin");
  EXPECT_THROW(apply_edit(PointList{}, none), InputError);
  EXPECT_THROW(apply_edit(PointTiles(), none), InputError);
}

PointList sorted(PointList p) {
  std::sort(p.begin(), p.end(), [](const Point& a, const Point& b) {
    return std::make_tuple(a.x(), a.y(), a.z()) < std::make_tuple(b.x(), b.y(), b.z());
  });
  return p;
}

TEST(MapEditTiles, AnEditOfTheSquaresIsTheFlatEditAndSharesTheSquaresItCannotReach) {
  // 200 x 100 m: 8 x 4 squares of 32 m (x from -128 to 128, y from -64 to 64). A box removed
  // in one, a scan with its sensor origin in another, clearing a stale pile its beams pass
  // through; then a point in a square the map did not have.
  PointList old = synthetic::sample_heightfield(-100, -50, 100, 50, 0.5, [](double x, double) { return 0.01 * x; });
  old.emplace_back(10.0f, 10.0f, 0.56f);  // just above the beam to (14, 10)
  const PointTiles tiles(old);
  ASSERT_EQ(tiles.size(), old.size());
  ASSERT_EQ(tiles.tiles().size(), 8u * 4u);
  for (const PointTiles::Tile& t : tiles.tiles())
    for (const Point& p : *t.points) ASSERT_EQ(PointTiles::tile_of(p), std::make_pair(t.i, t.j)) << "each point in its square";
  MapEdit e;
  e.remove.push_back(box(-80, -30, -75, -25));
  e.sensor_origin = Eigen::Vector3d(1, 10, 1.5);  // the beams inside square (0, 0)
  for (double x = 14; x < 20; x += 0.1) e.add.push_back(Point(static_cast<float>(x), 10.0f, static_cast<float>(0.01 * x)));
  EditReport flat_rep, tiled_rep;
  PointList flat_removed, tiled_removed;
  const PointList flat = apply_edit(old, e, &flat_rep, &flat_removed);
  const PointTiles out = apply_edit(tiles, e, &tiled_rep, &tiled_removed);
  EXPECT_EQ(sorted(out.flatten()), sorted(flat));
  EXPECT_EQ(sorted(tiled_removed), sorted(flat_removed));
  EXPECT_EQ(tiled_rep.removed_in_regions, flat_rep.removed_in_regions);
  EXPECT_EQ(tiled_rep.cleared_by_beams, flat_rep.cleared_by_beams);
  EXPECT_EQ(tiled_rep.added, flat_rep.added);
  EXPECT_GE(flat_rep.cleared_by_beams, 1u) << "the pile";
  EXPECT_GT(flat_rep.removed_in_regions, 50u);
  // Squares the edit cannot reach are the same lists, not copies: all but the box's and the beams'.
  const auto shared = [](const PointTiles& a, const PointTiles& b) {
    std::size_t n = 0;
    for (const PointTiles::Tile& t : a.tiles())
      for (const PointTiles::Tile& o : b.tiles()) n += t.points == o.points;
    return n;
  };
  EXPECT_EQ(out.tiles().size(), tiles.tiles().size());
  EXPECT_EQ(shared(out, tiles), tiles.tiles().size() - 2);
  MapEdit east;
  east.add.push_back(Point(150.0f, 0.0f, 0.0f));
  const PointTiles grown = apply_edit(out, east);
  EXPECT_EQ(grown.tiles().size(), out.tiles().size() + 1);
  EXPECT_EQ(shared(grown, out), out.tiles().size());
  EXPECT_EQ(grown.bounds().max.x(), 150.0f);
  EXPECT_EQ(grown.bounds().min.x(), -100.0f);
  EXPECT_EQ(sorted(grown.flatten()), sorted(apply_edit(flat, east)));
}

TEST(MapEditTiles, ANonFinitePointIsRefusedNamingIt) {
  PointList pts = synthetic::sample_heightfield(0, 0, 5, 5, 0.5, [](double, double) { return 0.0; });
  pts[7] = Point(1, std::nanf(""), 0);
  try {
    PointTiles t(pts);
    FAIL() << "accepted a NaN";
  } catch (const InputError& err) {
    EXPECT_EQ(err.field(), "points");
    EXPECT_NE(std::string(err.what()).find("point 7"), std::string::npos) << err.what();
  }
}

// Squares made from a list given away are those made from a copy, and the list is let go of.
TEST(MapEditTiles, SquaresFromAListGivenAwayAreTheSquaresOfACopy) {
  synthetic::RoughTerrainOptions o;
  o.size = 120;  // 1.4 M points: past the pieces the list is let go of in
  PointList pts = synthetic::rough_terrain(o);
  const PointTiles copied(pts);
  PointList given = pts;
  const PointTiles moved(std::move(given));
  EXPECT_TRUE(given.empty());
  ASSERT_EQ(moved.size(), pts.size());
  ASSERT_EQ(moved.tiles().size(), copied.tiles().size());
  for (std::size_t n = 0; n < copied.tiles().size(); ++n) {
    const PointTiles::Tile &a = moved.tiles()[n], &b = copied.tiles()[n];
    EXPECT_EQ(std::tie(a.i, a.j), std::tie(b.i, b.j));
    ASSERT_EQ(a.points->size(), b.points->size());
    EXPECT_TRUE(std::equal(a.points->begin(), a.points->end(), b.points->begin())) << "square " << n;
    EXPECT_EQ(a.points->capacity(), a.points->size()) << "a square's list is exactly its points";
  }
}

}  // namespace
}  // namespace muons
