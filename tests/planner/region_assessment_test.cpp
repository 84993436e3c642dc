#include "muons/region_assessment.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>

#include "muons/error.hpp"
#include "muons/region_picture.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

// A 20 x 20 m map: a ramp (x < 0) too steep to drive across (roll) but fine along, a
// flat half, a wall and a 3 m hole.
std::shared_ptr<const TerrainMap> varied_map() {
  PointList pts = synthetic::sample_heightfield(-10, -10, 10, 10, 0.1, [](double x, double y) {
    if (x < 0) return 0.8 * y;              // 39 degrees: too much roll across it, too steep to climb
    if (x > 5 && x < 5.5) return 1.5;       // a wall
    return 0.0;
  });
  pts.erase(std::remove_if(pts.begin(), pts.end(), [](const Point& p) { return std::hypot(p.x() - 2.5, p.y() + 5) < 1.5; }),
            pts.end());  // the hole
  return TerrainMap::build(std::move(pts));
}

TEST(RegionAssessment, EveryCellIsWhatAssessSaysAtItsPose) {
  const auto map = varied_map();
  const TerrainAssessor ta(map, VehicleModel{});
  RegionSpec spec;
  spec.min_x = -11, spec.max_x = 11, spec.min_y = -9, spec.max_y = 9;  // reaches off the map in x
  spec.resolution = 1.0;
  spec.headings = {0.0, M_PI / 2, 2.4};
  const RegionAssessment r = assess_region(ta, spec);
  ASSERT_EQ(r.grid.columns, 22);
  ASSERT_EQ(r.grid.rows, 18);
  ASSERT_EQ(r.layers.size(), 3u);
  std::set<std::string> seen;
  for (std::size_t h = 0; h < spec.headings.size(); ++h)
    for (int row = 0; row < r.grid.rows; ++row)
      for (int col = 0; col < r.grid.columns; ++col) {
        const RegionCell& c = r.layers[h][row * r.grid.columns + col];
        const double x = -10.5 + col, y = 8.5 - row;  // row 0 is the north edge
        const Assessment a = ta.assess(x, y, spec.headings[h]);
        const std::string want = a.traversable ? "traversable" : a.reason.name();
        ASSERT_EQ(r.verdicts.at(c.verdict), want) << x << "," << y << " heading " << spec.headings[h];
        EXPECT_FLOAT_EQ(c.roll, static_cast<float>(a.pose.roll));
        EXPECT_FLOAT_EQ(c.pitch, static_cast<float>(a.pose.pitch));
        EXPECT_EQ(c.points, a.points);
        if (map->surface_z(x, y)) EXPECT_FLOAT_EQ(c.level, static_cast<float>(a.pose.z));
        else EXPECT_TRUE(std::isnan(c.level));
        seen.insert(want);
      }
  // The map shows what it was made to: drivable ground, the ramp's roll, the wall, the hole, the edge.
  for (const char* v : {"traversable", "roll", "obstacle", "hole", "off_map"}) EXPECT_TRUE(seen.count(v)) << v;
  EXPECT_EQ(r.verdicts[0], "traversable");
  EXPECT_GT(r.evaluations, 0u);
}

TEST(RegionAssessment, WorstOverHeadingsFailsWhereAnyHeadingFails) {
  const auto map = varied_map();
  const TerrainAssessor ta(map, VehicleModel{});
  RegionSpec each;
  each.min_x = -9, each.max_x = 9, each.min_y = -9, each.max_y = 9;
  each.resolution = 1.5;
  each.headings = evenly_spaced_headings(8, "worst_over_headings");
  RegionSpec worst = each;
  worst.worst = true;
  const RegionAssessment e = assess_region(ta, each), w = assess_region(ta, worst);
  ASSERT_EQ(w.layers.size(), 1u);
  int failing = 0, passing = 0;
  for (std::size_t i = 0; i < w.layers[0].size(); ++i) {
    bool all_pass = true;
    float max_roll = 0;
    std::string first_failure = "traversable";
    for (std::size_t h = 0; h < e.layers.size(); ++h) {
      const RegionCell& c = e.layers[h][i];
      if (c.verdict != 0 && all_pass) first_failure = e.verdicts[c.verdict];
      all_pass = all_pass && c.verdict == 0;
      max_roll = std::max(max_roll, std::abs(c.roll));
    }
    EXPECT_EQ(w.verdicts[w.layers[0][i].verdict], first_failure) << "cell " << i;
    EXPECT_FLOAT_EQ(std::abs(w.layers[0][i].roll), max_roll);
    (all_pass ? passing : failing)++;
  }
  // The flat half passes every heading; the ramp fails across it and climbing it.
  EXPECT_GT(passing, 0);
  EXPECT_GT(failing, 0);
}

TEST(RegionAssessment, BadSpecsNameTheField) {
  const auto map = varied_map();
  const TerrainAssessor ta(map, VehicleModel{});
  const auto field_of = [&](RegionSpec s) {
    try {
      assess_region(ta, s);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  RegionSpec ok;
  ok.min_x = -1, ok.max_x = 1, ok.min_y = -1, ok.max_y = 1;
  EXPECT_EQ(field_of(ok), "accepted");
  RegionSpec s = ok;
  s.max_x = -2;
  EXPECT_EQ(field_of(s), "max_x");
  s = ok;
  s.min_y = NAN;
  EXPECT_EQ(field_of(s), "min_y");
  s = ok;
  s.resolution = 0;
  EXPECT_EQ(field_of(s), "resolution");
  s = ok;
  s.resolution = 1e-4;  // 20,000 x 20,000 cells
  EXPECT_EQ(field_of(s), "resolution");
  s = ok;
  s.min_x = -1e57, s.max_x = 1e57;  // more cells than any integer holds (found by fuzzing AssessRegion)
  try {
    validate_region(s);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "resolution");
    EXPECT_NE(std::string(e.what()).find("4e+57 x 4 cells"), std::string::npos) << e.what();
  }
  s = ok;
  s.headings.clear();
  EXPECT_EQ(field_of(s), "headings");
  s = ok;
  s.headings = {0.0, INFINITY};
  EXPECT_EQ(field_of(s), "headings");
  EXPECT_THROW(evenly_spaced_headings(0, "worst_over_headings"), InputError);
  EXPECT_THROW(evenly_spaced_headings(65, "worst_over_headings"), InputError);
}

TEST(RegionPicture, EachVerdictHasItsColourAndThePathIsDrawnOverThem) {
  RegionAssessment r;
  r.grid = {100.0, 50.0, 1.0, 4, 2};  // x 100..104, y 48..50
  r.headings = {0.0};
  r.verdicts = {"traversable", "roll", "hole"};
  r.layers.assign(1, std::vector<RegionCell>(8));
  for (int i = 0; i < 8; ++i) r.layers[0][i].verdict = static_cast<uint8_t>(i < 4 ? 0 : (i < 6 ? 1 : 2));
  RegionPictureOptions o;
  o.path = {{100.2, 49.5}, {103.8, 49.5}};  // along the north row's middle
  o.title = {"test"};
  o.map_pixels = 400;  // 100 pixels per cell
  const Canvas c = region_picture(r, o);
  const auto same = [](Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; };
  const int m = 12;  // the map's margin
  const auto cell_px = [&](int row, int col, int dx, int dy) { return c.get(m + col * 100 + dx, m + row * 100 + dy); };
  EXPECT_TRUE(same(cell_px(0, 1, 50, 20), verdict_colour("traversable")));  // away from the path
  EXPECT_TRUE(same(cell_px(1, 0, 50, 50), verdict_colour("roll")));
  EXPECT_TRUE(same(cell_px(1, 3, 50, 50), verdict_colour("hole")));
  EXPECT_TRUE(same(cell_px(0, 2, 50, 50), (Rgb{0, 0, 0})));  // the path's black line
  EXPECT_FALSE(same(verdict_colour("roll"), verdict_colour("hole")));
  // The panel holds the legend's text and the north arrow: dark pixels right of the map.
  int dark = 0;
  for (int y = 0; y < c.height(); ++y)
    for (int x = m + 400 + m; x < c.width(); ++x) dark += c.get(x, y).r < 50 && c.get(x, y).g < 50;
  EXPECT_GT(dark, 500);
  test::TempDir dir;
  write_region_png(dir.file("r.png"), r, o);
  std::ifstream f(dir.file("r.png"), std::ios::binary);
  char sig[8];
  f.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  o.layer = 1;
  EXPECT_THROW(region_picture(r, o), InputError);
}

}  // namespace
}  // namespace muons
