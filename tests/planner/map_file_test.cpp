// TerrainMap::save and open: a saved map opens as the same map bit for bit, reading no point
// until a query asks for it; an update of an opened map is the whole build's; a damaged
// directory is refused naming the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <string>

#include <malloc.h>
#include <unistd.h>

#include "muons/map_edit.hpp"
#include "muons/point_tiles.hpp"
#include "muons/random.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/terrain_map.hpp"
#include "same_map.hpp"
#include "test_maps.hpp"

namespace muons {
namespace {

PointList site(double size = 100) {
  synthetic::RoughTerrainOptions o;
  o.size = size;
  o.seed = 6;
  PointList pts = synthetic::rough_terrain(o);
  const auto height = synthetic::rough_terrain_height(o);
  Rng rng(3);  // stray returns: the map has outliers removed, and says so
  for (int k = 0; k < 20; ++k) {
    const float x = static_cast<float>(rng.uniform(-40, 40)), y = static_cast<float>(rng.uniform(-40, 40));
    pts.emplace_back(x, y, static_cast<float>(height(x, y) + 2.5));
  }
  return pts;
}

long resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  long size = 0, resident = 0;
  statm >> size >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

std::uintmax_t directory_bytes(const std::string& dir) {
  std::uintmax_t n = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir)) n += f.file_size();
  return n;
}

TEST(MapFile, ASavedMapOpensAsTheSameMapReadingNoPointUntilAsked) {
  const PointList pts = site();
  const auto built = TerrainMap::build(PointList(pts));
  ASSERT_GT(built->stats().outliers_removed, 0u);
  test::TempDir dir;
  built->save(dir.file("map"));
  const std::uintmax_t bytes = directory_bytes(dir.file("map"));
  ASSERT_GT(bytes, 30u * pts.size());  // points, normals, roughness, spacing: 33 B a point

  const long before = resident_bytes();
  const auto opened = TerrainMap::open(dir.file("map"));
  const long opening = resident_bytes() - before;
  EXPECT_LT(opening, static_cast<long>(bytes / 20)) << "opening read the tiles";
  EXPECT_EQ(opened->caster().tiles_ready(), 0u);
  ASSERT_TRUE(opened->surface_z(0, 0));  // one cast: the tiles under it paged in, not the map
  EXPECT_LT(resident_bytes() - before, static_cast<long>(bytes / 4));

  // Opened beside the map it was saved from, it shares the scenes that map's casts built.
  ASSERT_TRUE(built->surface_z(20, -20));
  const std::size_t built_scenes = built->caster().tiles_ready();
  ASSERT_GT(built_scenes, 0u);
  EXPECT_EQ(TerrainMap::open(dir.file("map"), 1, built.get())->caster().tiles_ready(), built_scenes);
  const auto other = TerrainMap::build(site(60));
  other->save(dir.file("other"));
  ASSERT_TRUE(other->surface_z(20, -20));
  EXPECT_EQ(TerrainMap::open(dir.file("map"), 1, other.get())->caster().tiles_ready(), 0u) << "not the map saved";

  EXPECT_EQ(opened->stats().points, built->stats().points);
  EXPECT_EQ(opened->stats().thinned, built->stats().thinned);
  EXPECT_EQ(opened->grid().runs().size(), built->grid().runs().size());
  EXPECT_EQ(opened->grid().start(), built->grid().start());
  test::expect_same_map(*opened, *built);
}

TEST(MapFile, AnUpdateOfAnOpenedMapIsTheWholeBuildsMap) {
  const PointList pts = site(70);
  test::TempDir dir;
  TerrainMap::build(PointList(pts))->save(dir.file("map"));
  const auto opened = TerrainMap::open(dir.file("map"));
  MapEdit e;
  e.remove = {{{{10, 10}, {16, 10}, {16, 16}, {10, 16}}, {}, {}}};
  PointList removed;
  const PointTiles edited = apply_edit(PointTiles(pts), e, nullptr, &removed);
  const auto updated = TerrainMap::update(*opened, edited, removed, e.add);
  ASSERT_TRUE(updated->stats().incremental) << updated->stats().rebuilt_whole_because;
  EXPECT_GT(updated->stats().tiles_shared, 0u);  // pages of the opened files, mapped again
  test::expect_same_map(*updated, *TerrainMap::build(edited.flatten()));
  // Saved as version 2 beside version 1: only the tiles it did not share are written.
  updated->save(dir.file("map"), 2, opened.get());
  std::size_t written = 0, tiles = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir.file("map")))
    written += f.path().filename().string().rfind("tile_", 0) == 0 && f.path().filename().string().find(".v2.bin") != std::string::npos;
  for (const auto& run : updated->grid().runs()) tiles += run.count > 0;
  EXPECT_EQ(written, tiles - updated->stats().tiles_shared);
  EXPECT_LT(written, tiles);
  test::expect_same_map(*TerrainMap::open(dir.file("map"), 2), *updated);
  // Version 1's own files go; version 2 still opens, whose shared tiles are version 1's files.
  TerrainMap::keep_saved(dir.file("map"), 2);
  EXPECT_THROW(TerrainMap::open(dir.file("map"), 1), std::runtime_error);
  test::expect_same_map(*TerrainMap::open(dir.file("map"), 2), *updated);
}

// A map built tile by tile into its files is the whole build's, bit for bit, whatever its
// strays, sparse parts or thread count.
TEST(MapFile, ABuildStraightIntoFilesIsTheWholeBuildsMap) {
  test::TempDir dir;
  int n = 0;
  const auto expect_same_build = [&](const PointList& pts, const MapOptions& o, const char* what) {
    SCOPED_TRACE(what);
    const std::string at = dir.file("map" + std::to_string(n++));
    const auto want = TerrainMap::build(PointList(pts), o);
    const auto got = TerrainMap::build_saved(PointTiles(pts), o, Eigen::Vector3d::Zero(), at);
    EXPECT_EQ(got->grid().lattice().nx, want->grid().lattice().nx);
    EXPECT_EQ(got->grid().start(), want->grid().start());
    EXPECT_EQ(got->stats().thinned, want->stats().thinned);
    EXPECT_EQ(got->caster().extents().size(), want->caster().extents().size());
    EXPECT_TRUE(got->caster().extents() == want->caster().extents());
    test::expect_same_map(*got, *want);
    EXPECT_TRUE(std::filesystem::exists(at + "/meta.v1.bin"));
    return got;
  };
  PointList pts = site();  // 100 m: 4 x 4 tiles, strays inside
  const auto built = expect_same_build(pts, {}, "strays");
  ASSERT_GT(built->stats().outliers_removed, 0u);
  ASSERT_GE(built->grid().runs().size(), 9u);
  MapOptions one_thread;
  one_thread.threads = 1;
  expect_same_build(pts, one_thread, "one thread");
  MapOptions keep;
  keep.remove_outliers = false;
  expect_same_build(pts, keep, "outliers kept");
  // A stray beyond every other point's x: removing it moves the lattice's far side.
  const Bounds b = bounds_of(pts);
  const auto height = synthetic::rough_terrain_height([] {
    synthetic::RoughTerrainOptions o;
    o.size = 100;
    o.seed = 6;
    return o;
  }());
  pts.emplace_back(b.max.x() + 0.03f, 5.f, static_cast<float>(height(b.max.x(), 5) + 6.0));
  const auto edge = expect_same_build(pts, {}, "a stray at the edge");
  EXPECT_EQ(edge->stats().outliers_removed, built->stats().outliers_removed + 1);
  // A sparse part (1 m posts over a third of the map): neighbourhoods four times as wide there.
  PointList sparse;
  for (const Point& p : pts)
    if (p.x() < 15 || (std::fmod(std::abs(p.x()), 1.0f) < 0.1f && std::fmod(std::abs(p.y()), 1.0f) < 0.1f)) sparse.push_back(p);
  const auto wide = expect_same_build(sparse, {}, "a sparse part");
  EXPECT_GT(wide->spacing_at(30, 0), 0.5f);
  // A patch dense enough to thin: built whole, then saved.
  PointList dense = site(40);
  Rng rng(9);
  const Point at = dense[dense.size() / 2];
  for (int k = 0; k < 50000; ++k)  // 1 mm apart, as by a terrestrial scanner's tripod
    dense.emplace_back(at.x() + static_cast<float>(rng.uniform(0, 0.3)), at.y() + static_cast<float>(rng.uniform(0, 0.3)), at.z());
  EXPECT_GT(expect_same_build(dense, {}, "thinned")->stats().thinned, 0u);
}

// A ray-cast tile released (its scene, its arrays' pages) comes back as it was on the next
// cast that needs it; the tiles a cast used carry the epoch it ran in.
TEST(MapFile, AReleasedTileIsBuiltAgainAsItWas) {
  test::TempDir dir;
  const auto map = TerrainMap::build_saved(PointTiles(site()), {}, Eigen::Vector3d::Zero(), dir.file("map"));
  ASSERT_TRUE(map->on_files());
  EXPECT_FALSE(TerrainMap::build(site(40))->on_files());
  Rng rng(4);
  std::vector<std::pair<double, double>> at(3000);
  for (auto& p : at) p = {rng.uniform(-49, 49), rng.uniform(-49, 49)};
  std::vector<std::optional<double>> before;
  for (const auto& [x, y] : at) before.push_back(map->surface_z(x, y));
  const std::size_t built = map->caster().tiles_ready();
  ASSERT_EQ(built, map->caster().built_tiles().size());
  ASSERT_GT(built, 4u);
  const long held = resident_bytes();
  for (const SurfaceCaster::BuiltTile& t : map->caster().built_tiles()) map->release_tile(t.tile);
  EXPECT_EQ(map->caster().tiles_ready(), 0u);
  malloc_trim(0);  // the scenes' memory back to the system, as the server does after releasing
  EXPECT_LT(resident_bytes(), held - static_cast<long>(20 * map->stats().points)) << "scenes and pages let go of";
  // One cast in a new epoch: only the tiles it asks are built, and they carry that epoch.
  const uint64_t epoch = SurfaceCaster::advance_epoch();
  ASSERT_TRUE(map->surface_z(10, 10));
  const auto again = map->caster().built_tiles();
  ASSERT_FALSE(again.empty());
  EXPECT_LE(again.size(), 4u);
  for (const SurfaceCaster::BuiltTile& t : again) EXPECT_EQ(t.used, epoch);
  std::size_t same = 0;
  for (std::size_t k = 0; k < at.size(); ++k) same += map->surface_z(at[k].first, at[k].second) == before[k];
  EXPECT_EQ(same, at.size());
  EXPECT_EQ(map->caster().tiles_ready(), built);
  test::expect_same_map(*map, *TerrainMap::build(site()));
}

TEST(MapFile, AMissingShortOrForeignFileIsRefusedNamingIt) {
  test::TempDir dir;
  const auto expect_refused = [&](const std::string& what) {
    try {
      TerrainMap::open(dir.file("map"));
      ADD_FAILURE() << "opened a map with " << what;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  expect_refused("meta.v1.bin: cannot be read");
  TerrainMap::build(site(40))->save(dir.file("map"));
  ASSERT_NO_THROW(TerrainMap::open(dir.file("map")));
  std::string tile;
  for (const auto& f : std::filesystem::directory_iterator(dir.file("map")))
    if (f.path().filename().string().rfind("tile_", 0) == 0) tile = f.path().string();
  ASSERT_FALSE(tile.empty());
  std::filesystem::resize_file(tile, std::filesystem::file_size(tile) - 4096);
  expect_refused(std::filesystem::path(tile).filename().string() + ": not the size");
  std::filesystem::remove(tile);
  expect_refused(std::filesystem::path(tile).filename().string() + ": cannot be opened");
  const std::string meta = dir.file("map") + "/meta.v1.bin";
  {
    std::fstream f(meta, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(std::filesystem::file_size(meta) / 2));
    f.put('\x5a');  // one byte changed in the middle (a column start, a density count...)
  }
  expect_refused("meta.v1.bin: its checksum does not match");
  std::filesystem::resize_file(meta, std::filesystem::file_size(meta) / 2);
  expect_refused("meta.v1.bin: ");
  { std::ofstream(meta, std::ios::binary) << "PLY\nnot a map"; }
  expect_refused("not a saved muons map");
}

}  // namespace
}  // namespace muons
