#include "muons/point_cloud_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <thread>
#include <vector>

#include "muons/error.hpp"
#include "muons/terrain_map.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

PointList sample_points() {
  PointList pts;
  for (int i = 0; i < 50; ++i) pts.emplace_back(0.1f * i, -0.05f * i, 0.01f * i * i);
  return pts;
}

void write(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string read(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The message of the InputError `f` throws (fails the test when it throws nothing).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return "";
}

TEST(PointCloudIo, RoundTripsEveryFormat) {
  test::TempDir dir;
  const PointList pts = sample_points();
  for (const char* name : {"map.pcd", "map.ply", "map.xyz"}) {
    save_point_cloud(dir.file(name), pts);
    const LoadedCloud c = load_point_cloud(dir.file(name));
    ASSERT_EQ(c.points.size(), pts.size()) << name;
    for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_EQ(c.points[i], pts[i]) << name << " point " << i;
    EXPECT_EQ(c.report.points_in_file, pts.size());
  }
}

// Writers saving the same path at once (muons-sim clients filling one cache) each put a
// whole file in place: every save succeeds, the file is one of theirs, no temporary is left.
TEST(PointCloudIo, SavesOfOnePathAtOnceEachPutAWholeFileInPlace) {
  test::TempDir dir;
  const std::string path = dir.file("map.pcd");
  PointList a = sample_points(), b;
  for (int i = 0; i < 20000; ++i) b.emplace_back(0.5f * i, 1.0f, -2.0f);
  std::vector<std::thread> writers;
  std::atomic<int> failed{0};
  for (int w = 0; w < 4; ++w)
    writers.emplace_back([&, w] {
      for (int k = 0; k < 20; ++k) try {
          save_point_cloud(path, w % 2 ? b : a);
        } catch (const InputError&) {
          ++failed;
        }
    });
  for (auto& t : writers) t.join();
  EXPECT_EQ(failed.load(), 0);
  const std::size_t n = load_point_cloud(path).points.size();
  EXPECT_TRUE(n == a.size() || n == b.size()) << n;
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(std::filesystem::path(path).parent_path())) ++files;
  EXPECT_EQ(files, 1) << "a temporary file was left behind";
}

TEST(PointCloudIo, ReadsAsciiPcdAndPlyWithExtraFields) {
  test::TempDir dir;
  write(dir.file("a.pcd"),
        "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
        "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n1 2 3 9\n4 5 6 9\n7 8 9.5 9\n");
  LoadedCloud c = load_point_cloud(dir.file("a.pcd"));
  ASSERT_EQ(c.points.size(), 3u);
  EXPECT_EQ(c.points[2], Point(7, 8, 9.5f));
  write(dir.file("a.ply"),
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\n"
        "property uchar red\nend_header\n1 2 3 255\n-4 -5 -6 0\n");
  c = load_point_cloud(dir.file("a.ply"));
  ASSERT_EQ(c.points.size(), 2u);
  EXPECT_EQ(c.points[1], Point(-4, -5, -6));
}

// Files PCL wrote (tests/planner/data, made with pcl::io 1.13): a binary_compressed PCD of
// x y z intensity, and a mesh as binary and ASCII PLY with faces after the vertices.
TEST(PointCloudIo, ReadsWhatPclWritesCompressedPcdAndMeshPly) {
  const std::string data = MUONS_TEST_DATA_DIR;
  const auto expected = [](std::size_t k) {  // the cloud PCL was given: 40 x 30 posts
    const int i = static_cast<int>(k / 30), j = static_cast<int>(k % 30);
    return Point(0.2f * i, 0.3f * j - 2, 0.01f * i * j);
  };
  for (const char* name : {"pcl_binary_compressed.pcd", "pcl_mesh_binary.ply", "pcl_mesh_ascii.ply"}) {
    SCOPED_TRACE(name);
    const LoadedCloud c = load_point_cloud(data + "/" + name);
    ASSERT_EQ(c.points.size(), 1200u);
    const float tol = std::string(name).find("ascii") != std::string::npos ? 1e-4f : 0.0f;  // printed digits
    for (std::size_t k = 0; k < c.points.size(); ++k)
      ASSERT_LE((c.points[k] - expected(k)).cwiseAbs().maxCoeff(), tol) << "point " << k;
  }
  // A flipped byte inside the compressed data: refused with the reason, never read past.
  const std::string bytes = read(data + "/pcl_binary_compressed.pcd");
  test::TempDir dir;
  for (std::size_t at : {bytes.size() - 1, bytes.find("DATA binary_compressed\n") + 40}) {
    std::string bad = bytes;
    bad[at] = static_cast<char>(bad[at] ^ 0xff);
    write(dir.file("bad.pcd"), bad);
    try {
      const LoadedCloud c = load_point_cloud(dir.file("bad.pcd"));
      EXPECT_EQ(c.points.size(), 1200u);  // a literal byte changed: still 1200 points
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("binary_compressed"), std::string::npos) << e.what();
    }
  }
  write(dir.file("cut.pcd"), bytes.substr(0, bytes.size() - 100));
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("cut.pcd")); }).find("truncated"), std::string::npos);
}

TEST(PointCloudIo, ReadsBigEndianPlyAsLittleEndian) {
  test::TempDir dir;
  for (bool big : {false, true}) {
    std::string f = std::string("ply\nformat binary_") + (big ? "big" : "little") +
                    "_endian 1.0\nelement vertex 3\nproperty double x\nproperty float y\nproperty float z\n"
                    "property list uchar int idx\nend_header\n";
    for (int k = 0; k < 3; ++k) {
      const auto put = [&](auto v) {
        char b[sizeof v];
        std::memcpy(b, &v, sizeof v);
        if (big) std::reverse(b, b + sizeof v);
        f.append(b, sizeof v);
      };
      put(1.5 * k);
      put(-2.0f * k);
      put(0.25f * k);
      f.push_back(static_cast<char>(k));  // a list of k ints per vertex
      for (int m = 0; m < k; ++m) put(int32_t{m});
    }
    write(dir.file("v.ply"), f);
    const LoadedCloud c = load_point_cloud(dir.file("v.ply"));
    ASSERT_EQ(c.points.size(), 3u) << (big ? "big" : "little");
    EXPECT_EQ(c.points[2], Point(3.0f, -4.0f, 0.5f)) << (big ? "big" : "little");
  }
}

// Inputs the fuzzers found (tests/fuzz/regressions): files that crashed PCL's readers are
// refused with a reason naming the file; one that took seconds to index (a hundred points
// spread over kilometres) loads and becomes a map, or is refused, at once.
TEST(PointCloudIo, FuzzerFindingsAreRefusedWithAReasonOrLoadAtOnce) {
  int seen = 0;
  for (const auto& entry : std::filesystem::directory_iterator(MUONS_FUZZ_REGRESSIONS_DIR)) {
    const std::string name = entry.path().filename().string();
    LoadOptions options;
    options.format = parse_cloud_format(name.substr(0, name.find('-')));
    SCOPED_TRACE(name);
    const auto t0 = std::chrono::steady_clock::now();
    try {
      LoadedCloud c = load_point_cloud(entry.path().string(), options);
      EXPECT_NE(name.find("timeout"), std::string::npos) << "a crash input should be refused";
      TerrainMap::build(std::move(c.points), {}, c.origin);
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();  // names the file
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
    ++seen;
  }
  EXPECT_GE(seen, 3);
}

TEST(PointCloudIo, ReadsTheRealScannedMaps) {
  const std::string dir = MUONS_REALMAPS_DIR;
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "no real maps at " << dir;
  const LoadedCloud nm = load_point_cloud(dir + "/pdal_4_6_crop_newmexico.pcd");
  EXPECT_EQ(nm.points.size(), 23875u);
  const LoadedCloud isprs = load_point_cloud(dir + "/isprs_samp52-utm.pcd");
  EXPECT_EQ(isprs.points.size(), 22474u);
  for (const auto* c : {&nm, &isprs})
    for (const Point& p : c->points) ASSERT_TRUE(p.allFinite());
}

TEST(PointCloudIo, NamesTheFileAndTheProblem) {
  test::TempDir dir;
  const PointList pts = sample_points();
  save_point_cloud(dir.file("good.pcd"), pts);
  const std::string good = read(dir.file("good.pcd"));

  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("missing.pcd")); }).find("missing.pcd: cannot open"),
            std::string::npos);

  write(dir.file("cut.pcd"), good.substr(0, good.size() - 100));
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("cut.pcd")); }).find("cut.pcd: truncated"), std::string::npos);

  std::string lie = good;
  lie.replace(lie.find("POINTS 50"), 9, "POINTS 60");
  lie.replace(lie.find("WIDTH 50"), 8, "WIDTH 60");
  write(dir.file("lie.pcd"), lie);
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("lie.pcd")); }).find("declares 60 points"), std::string::npos);

  std::string mismatch = good;
  mismatch.replace(mismatch.find("POINTS 50"), 9, "POINTS 40");
  write(dir.file("mismatch.pcd"), mismatch);
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("mismatch.pcd")); }).find("WIDTH x HEIGHT"), std::string::npos);

  write(dir.file("short.pcd"),
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n1 2 3\n");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("short.pcd")); }).find("truncated"), std::string::npos);

  write(dir.file("empty.pcd"),
        "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("empty.pcd")); }).find("empty"), std::string::npos);

  write(dir.file("noxyz.pcd"),
        "VERSION 0.7\nFIELDS a b c\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("noxyz.pcd")); }).find("no 'x' field"), std::string::npos);

  // PCL's readers turn a malformed number into a value; ours name the line and the token.
  write(dir.file("word.pcd"), "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                              "POINTS 2\nDATA ascii\n1 2 3\nabc.0158 5 6\n");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("word.pcd")); }).find("line 11: 'abc.0158' is not a number"),
            std::string::npos)
      << error_of([&] { load_point_cloud(dir.file("word.pcd")); });
  write(dir.file("word.ply"), "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                              "property float z\nend_header\n1 2 3\n4 5 6x\n");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("word.ply")); }).find("line 9: '6x' is not a number"), std::string::npos)
      << error_of([&] { load_point_cloud(dir.file("word.ply")); });

  write(dir.file("junk.pcd"), "hello world\n");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("junk.pcd")); }).find("not a PCD file"), std::string::npos);

  save_point_cloud(dir.file("good.ply"), pts);
  const std::string ply = read(dir.file("good.ply"));
  write(dir.file("cut.ply"), ply.substr(0, ply.size() - 7));
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("cut.ply")); }).find("cut.ply: truncated"), std::string::npos);

  write(dir.file("odd.xyz"), std::string(25, '\0'));
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("odd.xyz")); }).find("not a multiple of 12"), std::string::npos);
  write(dir.file("zero.xyz"), "");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("zero.xyz")); }).find("empty"), std::string::npos);

  write(dir.file("map.las"), "x");  // LAS by its extension, but not LAS inside
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("map.las")); }).find("not a LAS file"), std::string::npos);
  write(dir.file("map.e57"), "x");
  EXPECT_NE(error_of([&] { load_point_cloud(dir.file("map.e57")); }).find("cannot tell the format"), std::string::npos);
  EXPECT_NE(error_of([] { parse_cloud_format("e57"); }).find("format: unknown"), std::string::npos);
  EXPECT_THROW(save_point_cloud(dir.file("out.las"), PointList{Point(0, 0, 0)}), InputError);  // read only
}

TEST(PointCloudIo, NonFinitePointsAreRefusedOrRemovedAndCounted) {
  test::TempDir dir;
  PointList pts = sample_points();
  pts[3].x() = std::numeric_limits<float>::quiet_NaN();
  pts[7].z() = std::numeric_limits<float>::infinity();
  save_point_cloud(dir.file("nan.pcd"), pts);
  const std::string msg = error_of([&] { load_point_cloud(dir.file("nan.pcd")); });
  EXPECT_NE(msg.find("2 of 50 points have non-finite"), std::string::npos) << msg;
  LoadOptions drop;
  drop.non_finite = NonFinitePolicy::Remove;
  const LoadedCloud c = load_point_cloud(dir.file("nan.pcd"), drop);
  EXPECT_EQ(c.points.size(), 48u);
  EXPECT_EQ(c.report.non_finite_removed, 2u);
  EXPECT_EQ(c.report.points_in_file, 50u);
}

}  // namespace
}  // namespace muons
