// The LAS reader against files written by other software (shared/realmaps/las, PDAL's test
// data) and against files we write ourselves from a known surface.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../support/las_writer.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

const std::string kLasDir = std::string(MUONS_REALMAPS_DIR) + "/las/";

#define SKIP_WITHOUT_LAS_DIR() \
  if (!std::filesystem::exists(kLasDir)) GTEST_SKIP() << "no " << kLasDir

std::vector<char> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::vector<char>& bytes) {
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

double header_double(const std::vector<char>& h, std::size_t at) {
  double v;
  std::memcpy(&v, h.data() + at, 8);
  return v;
}

std::string error_of(const std::string& path, const LoadOptions& o = {}) {
  try {
    load_point_cloud(path, o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Las, EveryFileOfOtherSoftwareReadsWithinItsHeadersBounds) {
  SKIP_WITHOUT_LAS_DIR();
  constexpr double ft = 0.3048, us_ft = 1200.0 / 3937.0;
  const struct {
    const char* file;
    std::size_t points;
    double unit;  // metres per coordinate unit, as the file declares it
  } files[] = {{"perm_1.0_0.las", 1, 1}, {"perm_1.0_1.las", 1, 1}, {"perm_1.1_0.las", 1, 1}, {"perm_1.1_1.las", 1, 1},
               {"perm_1.2_0.las", 1, 1}, {"perm_1.2_1.las", 1, 1}, {"perm_1.2_2.las", 1, 1}, {"perm_1.2_3.las", 1, 1},
               {"simple.las", 1065, 1}, {"1.2-with-color.las", 1065, 1}, {"noise-dirty.las", 1065, 1},
               {"extrabytes.las", 1065, 1}, {"test1_4.las", 1000, us_ft}, {"autzen_trim.las", 110000, ft},
               {"autzen_trim_7.las", 110000, ft}, {"4_6_crop.las", 23875, us_ft}};
  for (const auto& f : files) {
    const std::string path = kLasDir + f.file;
    const LoadedCloud c = load_point_cloud(path);
    EXPECT_EQ(c.report.format, CloudFormat::Las) << f.file;
    ASSERT_EQ(c.points.size(), f.points) << f.file;
    // The header's own extent (max x, min x, max y, min y, max z, min z at byte 179), in the
    // file's unit: every point read with scale and offset applied, in metres (and the local
    // origin added back), lies inside it.
    const std::vector<char> h = slurp(path);
    for (int a = 0; a < 3; ++a) {
      const double hi = f.unit * header_double(h, 179 + 16 * a), lo = f.unit * header_double(h, 187 + 16 * a);
      double min = 1e300, max = -1e300;
      for (const Point& p : c.points) min = std::min(min, p[a] + c.origin[a]), max = std::max(max, p[a] + c.origin[a]);
      const double slack = 0.01;  // float32 storage, millimetres near the local origin
      EXPECT_GE(min, lo - slack) << f.file << " axis " << a;
      EXPECT_LE(max, hi + slack) << f.file << " axis " << a;
      if (f.points > 1) {
        EXPECT_NEAR(max - min, hi - lo, 0.02 * (hi - lo) + slack) << f.file << " axis " << a;
      }
    }
  }
}

TEST(Las, VersionsAndFormatsAgreeOnTheSamePoints) {
  SKIP_WITHOUT_LAS_DIR();
  // PDAL's permutations hold one point in every classic version x format.
  const Point p0 = load_point_cloud(kLasDir + "perm_1.0_0.las").points.at(0);
  for (const char* f : {"perm_1.0_1.las", "perm_1.1_0.las", "perm_1.1_1.las", "perm_1.2_0.las", "perm_1.2_1.las",
                        "perm_1.2_2.las", "perm_1.2_3.las"})
    EXPECT_EQ(load_point_cloud(kLasDir + f).points.at(0), p0) << f;
  // Autzen as LAS 1.2 format 3 and as LAS 1.4 format 7: the same 110,000 points in order.
  const PointList a = load_point_cloud(kLasDir + "autzen_trim.las").points;
  const PointList b = load_point_cloud(kLasDir + "autzen_trim_7.las").points;
  ASSERT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += (a[i] - b[i]).norm() > 1e-3f;
  EXPECT_EQ(differ, 0u);
  // Extra bytes after each record (61-byte records of format 3) do not shift the points.
  const PointList s = load_point_cloud(kLasDir + "simple.las").points;
  const PointList e = load_point_cloud(kLasDir + "extrabytes.las").points;
  ASSERT_EQ(s.size(), e.size());
  EXPECT_EQ(s.front(), e.front());
  EXPECT_EQ(s.back(), e.back());
}

TEST(Las, TheFilesLengthUnitIsReadAndItsCoordinatesConvertedToMetres) {
  SKIP_WITHOUT_LAS_DIR();
  const struct {
    const char* file;
    const char* units;
    const char* crs;  // a part of it
  } files[] = {{"autzen_trim.las", "foot, from the file's GeoTIFF keys", "NAD_1983_HARN_Lambert_Conformal_Conic"},
               {"autzen_trim_7.las", "foot, from the file's WKT", "NAD_1983_HARN_Lambert_Conformal_Conic"},
               {"4_6_crop.las", "US survey foot, from the file's GeoTIFF keys", "EPSG:2903"},
               {"test1_4.las", "US survey foot, from the file's WKT", "New Mexico Central (ftUS)"},
               {"perm_1.2_0.las", "metre, from the file's GeoTIFF keys", "EPSG:26915"},
               {"simple.las", "metre, assumed (the file declares no unit)", ""}};
  for (const auto& f : files) {
    const LoadedCloud c = load_point_cloud(kLasDir + f.file);
    EXPECT_EQ(c.report.units, f.units) << f.file;
    EXPECT_NE(c.report.crs.find(f.crs), std::string::npos) << f.file << ": " << c.report.crs;
  }
  // Autzen's header says feet (ProjLinearUnits 9002): read as metres its spacing is 0.56 m,
  // not the 1.8 "m" the feet would make it; asked to read the feet as metres, it is 1/0.3048 larger.
  const LoadedCloud m = load_point_cloud(kLasDir + "autzen_trim.las");
  LoadOptions as_metres;
  as_metres.units = "m";
  const LoadedCloud f = load_point_cloud(kLasDir + "autzen_trim.las", as_metres);
  EXPECT_EQ(f.report.units, "metre, as the request says");
  const double spacing = TerrainMap::build(PointList(m.points))->stats().spacing;
  EXPECT_GT(spacing, 0.4);
  EXPECT_LT(spacing, 0.7);
  EXPECT_NEAR(TerrainMap::build(PointList(f.points))->stats().spacing / spacing, 1 / 0.3048, 0.06);  // an estimate on a grid
  for (std::size_t i = 0; i < m.points.size(); i += 9973)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(m.points[i][a] + m.origin[a], 0.3048 * (f.points[i][a] + f.origin[a]), 2e-3);
  as_metres.units = "furlong";
  EXPECT_NE(error_of(kLasDir + "autzen_trim.las", as_metres).find("must be metre (m), foot (ft) or us-foot"), std::string::npos);
}

TEST(Las, GroundOnlyKeepsClassTwoAndCountsTheRest) {
  SKIP_WITHOUT_LAS_DIR();
  LoadOptions o;
  o.ground_only = true;
  const LoadedCloud g = load_point_cloud(kLasDir + "autzen_trim.las", o);
  EXPECT_GT(g.points.size(), 0u);
  EXPECT_GT(g.report.not_ground_removed, 0u);
  EXPECT_EQ(g.points.size() + g.report.not_ground_removed, 110000u);
  EXPECT_EQ(g.report.points_in_file, 110000u);
  // ground_only means nothing for formats without a classification.
  test::TempDir dir;
  save_point_cloud(dir.file("m.pcd"), PointList{Point(0, 0, 0), Point(1, 0, 0), Point(0, 1, 0)});
  EXPECT_NE(error_of(dir.file("m.pcd"), o).find("ground_only"), std::string::npos);
}

TEST(Las, BrokenFilesGetAClearError) {
  SKIP_WITHOUT_LAS_DIR();
  EXPECT_NE(error_of(kLasDir + "no-points.las").find("empty"), std::string::npos);
  EXPECT_NE(error_of(kLasDir + "bad_vlr_count.las").find("variable-length records"), std::string::npos);
  EXPECT_NE(error_of(kLasDir + "garbage_nVariableLength.las").find("variable-length records"), std::string::npos);

  test::TempDir dir;
  const std::vector<char> simple = slurp(kLasDir + "simple.las");
  std::vector<char> cut(simple.begin(), simple.begin() + static_cast<long>(simple.size() / 2));
  spit(dir.file("cut.las"), cut);
  EXPECT_NE(error_of(dir.file("cut.las")).find("truncated"), std::string::npos) << error_of(dir.file("cut.las"));
  std::vector<char> laz = simple;
  laz[104] = static_cast<char>(laz[104] | 0x80);  // LASzip's compressed-data mark
  spit(dir.file("c.laz"), laz);
  EXPECT_NE(error_of(dir.file("c.laz")).find("LAZ"), std::string::npos);
  std::vector<char> v = simple;
  v[25] = 9;  // LAS 1.9
  spit(dir.file("v.las"), v);
  EXPECT_NE(error_of(dir.file("v.las")).find("version 1.9"), std::string::npos);
  std::vector<char> f = simple;
  f[104] = 11;
  spit(dir.file("f.las"), f);
  EXPECT_NE(error_of(dir.file("f.las")).find("format 11"), std::string::npos);
  std::vector<char> r = simple;
  r[105] = 20;  // format 3 records need 34 bytes
  r[106] = 0;
  spit(dir.file("r.las"), r);
  EXPECT_NE(error_of(dir.file("r.las")).find("record length 20"), std::string::npos);
  std::vector<char> magic = simple;
  magic[0] = 'X';
  spit(dir.file("m.las"), magic);
  EXPECT_NE(error_of(dir.file("m.las")).find("LASF"), std::string::npos);
}

// A LAS file of our own (1.2 format 1 and 1.4 format 6) from a known surface: upload
// the file and plan across it as across the same points in PCD.
TEST(Las, OurOwnFilesRoundTripAndPlan) {
  test::TempDir dir;
  const PointList pts = synthetic::sample_heightfield(-15, -8, 15, 8, 0.1, [](double x, double y) {
    return 0.5 * std::sin(0.2 * x) + 0.3 * std::cos(0.25 * y);
  });
  for (int format : {1, 6}) {
    const std::string path = dir.file("f" + std::to_string(format) + ".las");
    test::write_las(path, pts, format, {100.0, -50.0, 10.0});
    const LoadedCloud c = load_point_cloud(path);
    ASSERT_EQ(c.points.size(), pts.size());
    EXPECT_TRUE(c.origin.isZero());  // small coordinates need no local origin
    for (std::size_t i = 0; i < pts.size(); i += 997)
      EXPECT_LT((c.points[i] - pts[i] - Point(100, -50, 10)).norm(), 1e-3f) << i;
    PlanRequest req;
    req.start = {100 - 12, -50};
    req.goal = {100 + 12, -50};
    req.params = *find_parameter_set("PS3");
    const PlanResult res = plan(TerrainMap::build(PointList(c.points)), req);
    EXPECT_EQ(res.outcome, PlanOutcome::Success) << res.message;
  }
}

// The same surface in UTM coordinates (x ~ 5e5, y ~ 5e6 m, where float32 steps are 3-50 cm):
// the map keeps a local origin, plans in the file's coordinates as well as at the origin.
TEST(Las, UtmCoordinatesPlanAsWellAsLocalOnes) {
  test::TempDir dir;
  const PointList pts = synthetic::sample_heightfield(-15, -8, 15, 8, 0.1, [](double x, double y) {
    return 2.0 * std::exp(-(x * x + y * y) / 8.0);  // a hill to go round
  });
  const std::array<double, 3> utm = {512345.0, 5376543.0, 310.0};
  test::write_las(dir.file("utm.las"), pts, 6, utm);
  const LoadedCloud c = load_point_cloud(dir.file("utm.las"));
  EXPECT_EQ(c.origin.x(), 512000.0);
  EXPECT_EQ(c.origin.y(), 5376000.0);
  for (std::size_t i = 0; i < pts.size(); i += 991) {  // millimetres, not decimetres
    const Eigen::Vector3d world = c.points[i].cast<double>() + c.origin;
    EXPECT_NEAR(world.x(), pts[i].x() + utm[0], 2e-3);
    EXPECT_NEAR(world.y(), pts[i].y() + utm[1], 2e-3);
  }
  const auto utm_map = TerrainMap::build(PointList(c.points), {}, c.origin);
  EXPECT_NEAR(utm_map->world_bounds().min.x(), utm[0] - 15, 0.05);
  const auto local_map = TerrainMap::build(PointList(pts));
  PlanRequest req;
  req.params = *find_parameter_set("PS3");
  req.start = {-12, 0};
  req.goal = {12, 0};
  const PlanResult local = plan(local_map, req);
  ASSERT_EQ(local.outcome, PlanOutcome::Success) << local.message;
  req.start = {utm[0] - 12, utm[1]};
  req.goal = {utm[0] + 12, utm[1]};
  const PlanResult world = plan(utm_map, req);
  ASSERT_EQ(world.outcome, PlanOutcome::Success) << world.message;
  EXPECT_NEAR(world.path_length, local.path_length, 0.02 * local.path_length);
  EXPECT_NEAR(world.waypoints.front().x, utm[0] - 12, 1e-6);
  EXPECT_NEAR(world.waypoints.back().y, utm[1], 1e-6);
  EXPECT_NEAR(world.waypoints.front().z, utm[2], 0.05);  // the file's heights
  // Every waypoint is in the file's frame: on the hill's far side of its top, not near 0.
  for (const Pose& w : world.waypoints) {
    EXPECT_GT(w.x, utm[0] - 16);
    EXPECT_LT(std::abs(w.y - utm[1]), 9);
  }
}

}  // namespace
}  // namespace muons
