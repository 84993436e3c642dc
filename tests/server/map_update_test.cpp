// Live maps over the network: UpdateMap makes versions, durably, one writer at a time.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <thread>

#include "../support/server_api.hpp"
#include "muons/map_edit.hpp"

namespace muons {
namespace {

namespace fs = std::filesystem;

struct Update {
  v1::MapUpdateHeader header;
  std::string scan;  // the scan file's bytes
};

grpc::Status update(const Api& api, const Update& u, v1::UpdateMapResponse* out, std::size_t chunk = 64 << 10) {
  grpc::ClientContext ctx;
  api.prepare(ctx);
  auto w = api.stub->UpdateMap(&ctx, out);
  v1::UpdateMapRequest h;
  *h.mutable_header() = u.header;
  return test::write_chunked(*w, h, u.scan, chunk);
}

v1::MapInfo get(const Api& api, const std::string& key, grpc::Status* st = nullptr) {
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::GetMapRequest r;
  r.set_map(key);
  v1::MapInfo info;
  const grpc::Status s = api.stub->GetMap(&ctx, r, &info);
  if (st) *st = s;
  return info;
}

// A 2 m wide, 1.5 m tall block of points across the field at x = 4 (a pile dumped on the way).
PointList pile() {
  PointList p;
  for (double y = -10; y <= 10; y += 0.1)
    for (double z = 0.1; z <= 1.5; z += 0.1)
      for (double x = 3; x <= 5; x += 0.5) p.push_back(Point(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)));
  return p;
}

v1::MapRegion box(double x0, double y0, double x1, double y1) {
  v1::MapRegion r;
  r.set_min_x(x0);
  r.set_min_y(y0);
  r.set_max_x(x1);
  r.set_max_y(y1);
  return r;
}

std::vector<std::pair<double, double>> waypoints(const v1::PlanResponse& r) {
  std::vector<std::pair<double, double>> w;
  for (const auto& p : r.waypoints()) w.emplace_back(p.x(), p.y());
  return w;
}

class MapUpdateTest : public ::testing::Test {
 protected:
  test::TempDir dir;
  std::string data() const { return dir.file("data"); }
  std::string upload(const Api& api, const PointList& pts, const char* name = "field") {
    v1::MapInfo info;
    const grpc::Status st = api.upload(name, encoded(pts, CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD, &info);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return info.id();
  }
  std::string pcd(const PointList& pts) { return encoded(pts, CloudFormat::Pcd, dir); }
  Update adds_pile(const std::string& id) {  // the pile, as a scan
    Update u;
    u.header.set_map(id);
    u.header.set_add_format(v1::MAP_FORMAT_PCD);
    u.scan = pcd(pile());
    return u;
  }
};

TEST_F(MapUpdateTest, AScanAndARemovedBoxAreNewVersionsThatPlanAsTheSamePointsUploadedWhole) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload(api, field_points());
  v1::PlanResponse before;
  ASSERT_TRUE(api.plan(plan_request(id), &before).ok());
  ASSERT_EQ(before.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  EXPECT_EQ(before.map_version(), 1u);
  EXPECT_EQ(get(api, id).version(), 1u);

  // Version 2: the pile, added as a scan.
  const Update add = adds_pile(id);
  v1::UpdateMapResponse r2;
  grpc::Status st = update(api, add, &r2);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(r2.map().version(), 2u);
  EXPECT_EQ(r2.added(), pile().size());
  EXPECT_EQ(r2.map().point_count(), field_points().size() + pile().size());

  // Version 3: half of it removed again (a box, only above the ground), and a polygon of ground.
  Update rm;
  rm.header.set_map(id);
  rm.header.set_expected_version(2);
  v1::MapRegion half = box(2.5, -10.5, 5.5, 0);
  half.set_z_min(0.05);
  *rm.header.add_remove() = half;
  v1::MapRegion tri;
  for (auto [x, y] : {std::pair{-14.0, 8.0}, {-12.0, 8.0}, {-13.0, 9.5}}) {
    auto* v = tri.add_polygon();
    v->set_x(x);
    v->set_y(y);
  }
  *rm.header.add_remove() = tri;
  v1::UpdateMapResponse r3;
  st = update(api, rm, &r3);
  ASSERT_TRUE(st.ok()) << st.error_message();
  // Both versions were made from the one before, in memory, only where the edit reached.
  for (const v1::UpdateMapResponse* r : {&r2, &r3}) {
    EXPECT_TRUE(r->incremental()) << r->rebuilt_whole_because();
    EXPECT_GT(r->recomputed_points(), 0u);
    EXPECT_LT(r->recomputed_points(), r->map().point_count() / 2);
  }
  EXPECT_EQ(r3.map().version(), 3u);

  // The same edits in the library on the same points give the same points, in the same order.
  MapEdit e2;
  e2.add = pile();
  PointList v2 = apply_edit(field_points(), e2);
  MapEdit e3;
  e3.remove.push_back({{{2.5, -10.5}, {5.5, -10.5}, {5.5, 0}, {2.5, 0}}, 0.05, {}});
  e3.remove.push_back({{{-14, 8}, {-12, 8}, {-13, 9.5}}, {}, {}});
  EditReport rep;
  const PointList v3 = apply_edit(v2, e3, &rep);
  EXPECT_EQ(r3.removed_in_regions(), rep.removed_in_regions);
  EXPECT_GT(rep.removed_in_regions, 1000u);
  EXPECT_EQ(r3.map().point_count(), v3.size());

  // Plans on the updated map equal plans on those points uploaded whole; the first version still plans as before.
  const std::string whole = upload(api, v3, "whole");
  for (uint64_t seed : {1, 2, 3}) {
    v1::PlanResponse a, b;
    ASSERT_TRUE(api.plan(plan_request(id, "PS3", seed), &a).ok());
    ASSERT_TRUE(api.plan(plan_request(whole, "PS3", seed), &b).ok());
    EXPECT_EQ(a.map_version(), 3u);
    EXPECT_EQ(a.outcome(), v1::PLAN_OUTCOME_SUCCESS) << "the half of the pile left open";
    EXPECT_EQ(a.outcome(), b.outcome());
    EXPECT_EQ(waypoints(a), waypoints(b)) << "seed " << seed;
  }
  v1::PlanResponse old;
  ASSERT_TRUE(api.plan(plan_request(id + "@1"), &old).ok());
  EXPECT_EQ(old.map_version(), 1u);
  EXPECT_EQ(waypoints(old), waypoints(before));
  EXPECT_EQ(get(api, id + "@2").point_count(), v2.size());

  // Versions survive a restart.
  server.stop();
  test::ServerProcess again(data());
  Api api2(again);
  const v1::MapInfo info = get(api2, id);
  EXPECT_EQ(info.version(), 3u);
  EXPECT_EQ(info.point_count(), v3.size());
  v1::PlanResponse after;
  ASSERT_TRUE(api2.plan(plan_request(id, "PS3", 1), &after).ok());
  v1::PlanResponse b1;
  ASSERT_TRUE(api2.plan(plan_request(whole, "PS3", 1), &b1).ok());
  EXPECT_EQ(waypoints(after), waypoints(b1));
}

TEST_F(MapUpdateTest, ALoadOpensTheLatestVersionsSavedTilesAndPlansAsIngestingWould) {
  std::string id;
  std::vector<std::pair<double, double>> planned[3];
  {
    test::ServerProcess server(data());
    Api api(server);
    id = upload(api, field_points());
    const auto maps_tiles = [&](int version) {  // whether the server maps a tile file written for `version`
      std::ifstream maps("/proc/" + std::to_string(server.pid()) + "/maps");
      for (std::string line; std::getline(maps, line);)
        if (line.find(id + ".tiles/tile_") != std::string::npos && line.find(".v" + std::to_string(version) + ".bin") != std::string::npos)
          return true;
      return false;
    };
    // An upload is built tile by tile straight into its saved tiles: on disk, and the map the
    // server holds, by the time it is acknowledged.
    EXPECT_TRUE(fs::exists(data() + "/maps/" + id + ".tiles/meta.v1.bin"));
    EXPECT_TRUE(maps_tiles(1));
    const Update add = adds_pile(id);
    v1::UpdateMapResponse r;
    ASSERT_TRUE(update(api, add, &r).ok());
    for (uint64_t seed : {1, 2, 3}) {
      v1::PlanResponse p;
      ASSERT_TRUE(api.plan(plan_request(id, "PS3", seed), &p).ok());
      planned[seed - 1] = waypoints(p);
    }
    // Once the update is saved, the map in memory is again the one on its tiles' files.
    for (int k = 0; k < 600 && !maps_tiles(2); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_TRUE(maps_tiles(2));
    for (uint64_t seed : {1, 2, 3}) {
      v1::PlanResponse p;
      ASSERT_TRUE(api.plan(plan_request(id, "PS3", seed), &p).ok());
      EXPECT_EQ(waypoints(p), planned[seed - 1]) << "seed " << seed << ", on the tiles";
    }
    server.stop();  // after the saves queued (a graceful stop finishes them)
  }
  // Version 2 saved beside the map file (the tiles the pile changed written anew), version 1's
  // description gone.
  const std::string tiles = data() + "/maps/" + id + ".tiles";
  ASSERT_TRUE(fs::exists(tiles + "/meta.v2.bin"));
  EXPECT_FALSE(fs::exists(tiles + "/meta.v1.bin"));
  std::size_t v2_tiles = 0;
  for (const auto& f : fs::directory_iterator(tiles))
    v2_tiles += f.path().filename().string().rfind("tile_", 0) == 0 && f.path().filename().string().find(".v2.bin") != std::string::npos;
  EXPECT_GT(v2_tiles, 0u);

  test::ServerProcess server(data());
  Api api(server);
  for (uint64_t seed : {1, 2, 3}) {
    v1::PlanResponse p;
    ASSERT_TRUE(api.plan(plan_request(id, "PS3", seed), &p).ok());
    EXPECT_EQ(p.map_version(), 2u);
    EXPECT_EQ(waypoints(p), planned[seed - 1]) << "seed " << seed;
  }
  const std::string metrics = metrics_text(server.metrics_port());
  EXPECT_NE(metrics.find("muons_map_loads{from=\"tiles\"} 1"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("muons_map_loads{from=\"points\"} 0"), std::string::npos) << metrics;
  // An update of the opened map is made from it, where the edit reached; a deleted map's tiles go.
  Update rm;
  rm.header.set_map(id);
  *rm.header.add_remove() = box(2.5, -10.5, 5.5, 0);
  v1::UpdateMapResponse r3;
  ASSERT_TRUE(update(api, rm, &r3).ok());
  EXPECT_TRUE(r3.incremental()) << r3.rebuilt_whole_because();
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::DeleteMapRequest del;
  del.set_map(id);
  v1::DeleteMapResponse gone;
  ASSERT_TRUE(api.stub->DeleteMap(&ctx, del, &gone).ok());
  server.stop();
  EXPECT_FALSE(fs::exists(tiles));
  // Tiles left by a map deleted while its save ran elsewhere go at the next start; a map's stay.
  std::string kept;
  {
    test::ServerProcess s(data());
    kept = upload(Api(s), field_points(), "kept");
  }  // a graceful stop: its save is done
  fs::create_directories(data() + "/maps/0123456789abcdef.tiles");
  std::vector<std::pair<double, double>> on_tiles;
  {
    test::ServerProcess again(data());
    EXPECT_FALSE(fs::exists(data() + "/maps/0123456789abcdef.tiles"));
    EXPECT_TRUE(fs::exists(data() + "/maps/" + kept + ".tiles/meta.v1.bin"));
    v1::PlanResponse p;
    ASSERT_TRUE(Api(again).plan(plan_request(kept), &p).ok());
    on_tiles = waypoints(p);
  }
  // Without its tiles a map is ingested from its points (tile by tile, into files it maps and
  // removes at once), to the same plan.
  fs::remove_all(data() + "/maps/" + kept + ".tiles");
  test::ServerProcess ingesting(data());
  v1::PlanResponse p;
  ASSERT_TRUE(Api(ingesting).plan(plan_request(kept), &p).ok());
  EXPECT_EQ(waypoints(p), on_tiles);
  EXPECT_NE(metrics_text(ingesting.metrics_port()).find("muons_map_loads{from=\"points\"} 1"), std::string::npos);
  std::size_t scratch = 0;
  for (const auto& f : fs::recursive_directory_iterator(data() + "/tmp")) scratch += f.path().string().find(".tiles") != std::string::npos;
  EXPECT_EQ(scratch, 0u) << "the ingest's files stay only as the map's mappings";
}

// A map larger than --max-loaded-points stays loaded and plans: after each request the server
// lets go of its raw squares and of the ray-cast tiles used least recently (their scenes and
// pages), and a plan that needs them again builds them again, to the same path.
TEST_F(MapUpdateTest, AMapLargerThanTheLoadedLimitKeepsItsRecentTilesAndPlansTheSame) {
  constexpr uint64_t kLimit = 20000;  // the field holds 60 k points in 6 ray-cast tiles
  test::ServerProcess server(data(), {"--max-loaded-points", std::to_string(kLimit)});
  Api api(server);
  const std::string id = upload(api, field_points());
  const auto gauge = [&](const std::string& name) { return metric_value(server.metrics_port(), name); };
  std::vector<std::pair<double, double>> first;
  for (int round = 0; round < 3; ++round) {
    v1::PlanResponse p;
    ASSERT_TRUE(api.plan(plan_request(id), &p).ok());
    ASSERT_EQ(p.outcome(), v1::PLAN_OUTCOME_SUCCESS);
    if (round == 0) first = waypoints(p);
    EXPECT_EQ(waypoints(p), first) << "round " << round;
    const double held = gauge("muons_points_held");
    EXPECT_GT(held, 0.0) << "the tiles used last are kept";  // a plan across the field uses two 25 k-point tiles or more
    EXPECT_LE(held, static_cast<double>(kLimit)) << "round " << round;
    EXPECT_TRUE(get(api, id).loaded()) << "evicted whole";
  }
  const std::string metrics = metrics_text(server.metrics_port());
  EXPECT_NE(metrics.find("muons_map_loads{from=\"tiles\"} 0"), std::string::npos) << metrics;
  EXPECT_NE(metrics.find("muons_map_loads{from=\"points\"} 0"), std::string::npos) << metrics;
  // Its raw squares went: an update reads its points again, and is made where the edit reached.
  v1::UpdateMapResponse r;
  ASSERT_TRUE(update(api, adds_pile(id), &r).ok());
  EXPECT_EQ(r.map().version(), 2u);
  EXPECT_TRUE(r.incremental()) << r.rebuilt_whole_because();
  v1::PlanResponse after;
  ASSERT_TRUE(api.plan(plan_request(id), &after).ok());
  EXPECT_EQ(after.map_version(), 2u);
  EXPECT_LE(gauge("muons_points_held"), static_cast<double>(kLimit) + field_points().size() + pile().size())
      << "version 2 counts whole until its save";
}

TEST_F(MapUpdateTest, AScanFromItsSensorClearsThePileItsBeamsPassThrough) {
  test::ServerProcess server(data());
  Api api(server);
  PointList with_pile = field_points();
  const PointList p = pile();
  with_pile.insert(with_pile.end(), p.begin(), p.end());
  const std::string id = upload(api, with_pile);
  // The pile is gone: a scan from (0, 0, 1.2) of the ground beyond it (x 6..12).
  PointList scan;
  for (double x = 6; x <= 12; x += 0.05)
    for (double y = -3; y <= 3; y += 0.02) scan.push_back(Point(static_cast<float>(x), static_cast<float>(y), 0.0f));
  Update u;
  u.header.set_map(id);
  u.header.set_add_format(v1::MAP_FORMAT_PCD);
  u.header.mutable_sensor_origin()->set_x(0);
  u.header.mutable_sensor_origin()->set_y(0);
  u.header.mutable_sensor_origin()->set_z(1.2);
  u.scan = pcd(scan);
  v1::UpdateMapResponse r;
  const grpc::Status st = update(api, u, &r);
  ASSERT_TRUE(st.ok()) << st.error_message();
  MapEdit e;
  e.add = scan;
  e.sensor_origin = Eigen::Vector3d(0, 0, 1.2);
  EditReport rep;
  const PointList expected = apply_edit(with_pile, e, &rep);
  EXPECT_GT(rep.cleared_by_beams, 200u);
  EXPECT_EQ(r.cleared_by_beams(), rep.cleared_by_beams);
  EXPECT_EQ(r.map().point_count(), expected.size());
}

TEST_F(MapUpdateTest, BadUpdatesNameTheProblemAndLeaveTheMapAsItWas) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload(api, field_points());
  const auto expect_refused = [&](const Update& u, grpc::StatusCode code, const std::string& words) {
    v1::UpdateMapResponse r;
    const grpc::Status st = update(api, u, &r);
    EXPECT_EQ(st.error_code(), code) << words << ": " << st.error_message();
    EXPECT_NE(st.error_message().find(words), std::string::npos) << st.error_message();
    const v1::MapInfo info = get(api, id);
    EXPECT_EQ(info.version(), 1u) << words;
    EXPECT_EQ(info.point_count(), field_points().size()) << words;
  };
  const auto base = [&] {
    Update u;
    u.header.set_map(id);
    return u;
  };
  Update u = base();
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "would change nothing");
  u = base();
  *u.header.add_remove() = box(1, 1, 1, 5);
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "header.remove[0]");
  u = base();
  *u.header.add_remove() = box(0, 0, 1, 1);
  v1::MapRegion two;
  two.add_polygon()->set_x(1);
  two.add_polygon()->set_y(1);
  *u.header.add_remove() = two;
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "header.remove[1].polygon");
  u = base();
  v1::MapRegion z = box(0, 0, 1, 1);
  z.set_z_min(2);
  z.set_z_max(1);
  *u.header.add_remove() = z;
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "header.remove[0].z");
  u = base();
  u.header.set_add_format(v1::MAP_FORMAT_PCD);
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "no scan followed");
  u = base();
  u.scan = pcd(pile());
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "add_format");
  u = base();
  u.header.set_add_format(v1::MAP_FORMAT_XYZ);
  PointList nan_scan = pile();
  nan_scan[7].y() = std::nanf("");
  u.scan = encoded(nan_scan, CloudFormat::RawXyz, dir);
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "add");
  u = base();
  *u.header.add_remove() = box(0, 0, 1, 1);
  u.header.mutable_sensor_origin()->set_z(1);
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "header.sensor_origin");
  u = base();
  u.header.set_expected_version(4);
  *u.header.add_remove() = box(0, 0, 1, 1);
  expect_refused(u, grpc::StatusCode::ABORTED, "at version 1");
  u = base();
  *u.header.add_remove() = box(-20, -20, 20, 20);  // every point: no map left
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "cannot be used");
  u = base();
  u.header.set_map(id + "@1");
  *u.header.add_remove() = box(0, 0, 1, 1);
  expect_refused(u, grpc::StatusCode::INVALID_ARGUMENT, "latest version");
  u = base();
  u.header.set_map("no-such-map");
  *u.header.add_remove() = box(0, 0, 1, 1);
  v1::UpdateMapResponse r;
  EXPECT_EQ(update(api, u, &r).error_code(), grpc::StatusCode::NOT_FOUND);
  // Versions that do not exist.
  v1::PlanResponse resp;
  const grpc::Status st = api.plan(plan_request(id + "@2"), &resp);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_NE(st.error_message().find("versions kept: 1 to 1"), std::string::npos) << st.error_message();
  // Nothing of the refused scans is left behind.
  for (const auto& e : fs::recursive_directory_iterator(data() + "/tmp")) EXPECT_FALSE(e.is_regular_file()) << e.path();
}

TEST_F(MapUpdateTest, AKillDuringAStreamOfUpdatesKeepsEveryAcknowledgedOneAndNoTornOne) {
  std::string id;
  std::atomic<uint64_t> acked{0};
  const PointList ground = field_points();
  {
    test::ServerProcess server(data());
    Api api(server);
    id = upload(api, ground);
    // Update k adds ten points 2 cm above the ground at x = -14 + 0.1 k.
    std::thread writer([&] {
      for (int k = 1; k <= 200; ++k) {
        PointList add;
        for (int i = 0; i < 10; ++i) add.push_back(Point(static_cast<float>(-14 + 0.1 * k), static_cast<float>(-5 + i), 0.02f));
        Update u;
        u.header.set_map(id);
        u.header.set_add_format(v1::MAP_FORMAT_XYZ);
        u.scan = std::string(reinterpret_cast<const char*>(add.data()), add.size() * 12);
        v1::UpdateMapResponse r;
        if (!update(api, u, &r).ok()) return;
        EXPECT_EQ(r.map().version(), static_cast<uint64_t>(k + 1));
        acked = r.map().version();
      }
    });
    while (acked < 20) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    server.stop(SIGKILL);
    writer.join();
  }
  ASSERT_GE(acked.load(), 20u);
  test::ServerProcess server(data());
  Api api(server);
  const v1::MapInfo info = get(api, id);
  // Every acknowledged update, and perhaps the one in flight (written, not yet answered).
  EXPECT_GE(info.version(), acked.load());
  EXPECT_LE(info.version(), acked.load() + 1);
  EXPECT_EQ(info.point_count(), ground.size() + 10 * (info.version() - 1));
  // The next update follows on from there: nothing torn stands in its way.
  Update u;
  u.header.set_map(id);
  *u.header.add_remove() = box(-14.5, -6, -13.5, 6);
  v1::UpdateMapResponse r;
  ASSERT_TRUE(update(api, u, &r).ok());
  EXPECT_EQ(r.map().version(), info.version() + 1);
}

TEST_F(MapUpdateTest, APlanRunningAcrossAnUpdateKeepsTheVersionItStartedOn) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload(api, field_points());
  const v1::PlanRequest slow = slow_request(id);  // seconds of RRT*
  v1::PlanResponse during;
  std::thread planner([&] { EXPECT_TRUE(api.plan(slow, &during).ok()); });
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  const Update u = adds_pile(id);
  v1::UpdateMapResponse r;
  ASSERT_TRUE(update(api, u, &r).ok());
  planner.join();
  EXPECT_EQ(during.map_version(), 1u);
  ASSERT_EQ(during.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  // Its path crosses where the pile now stands across the whole field: valid on version 1 only.
  bool through_pile = false;
  for (const auto& p : during.waypoints()) through_pile |= p.x() > 3 && p.x() < 5;
  EXPECT_TRUE(through_pile);
  v1::PlanResponse later;
  ASSERT_TRUE(api.plan(plan_request(id), &later).ok());
  EXPECT_EQ(later.map_version(), 2u);
  EXPECT_NE(later.outcome(), v1::PLAN_OUTCOME_SUCCESS) << "version 2 has the pile across the field";
}

TEST_F(MapUpdateTest, ReplicasOnOneDirectorySeeEachOthersVersionsAndNeverWriteTheSameOne) {
  test::ServerProcess a(data()), b(data());
  Api api_a(a), api_b(b);
  const std::string id = upload(api_a, field_points());
  const Update u = adds_pile(id);
  v1::UpdateMapResponse r;
  ASSERT_TRUE(update(api_a, u, &r).ok());
  EXPECT_EQ(get(api_b, id).version(), 2u);
  EXPECT_EQ(get(api_b, id).point_count(), r.map().point_count());
  v1::PlanResponse pa, pb;
  ASSERT_TRUE(api_a.plan(plan_request(id), &pa).ok());
  ASSERT_TRUE(api_b.plan(plan_request(id), &pb).ok());
  EXPECT_EQ(pb.map_version(), 2u);
  EXPECT_EQ(waypoints(pa), waypoints(pb));
  // Both write at once: every version is written once, none lost.
  std::mutex mu;
  std::multiset<uint64_t> versions;
  const auto writer = [&](const Api& api, double y) {
    for (int k = 0; k < 8; ++k) {
      Update w;
      w.header.set_map(id);
      *w.header.add_remove() = box(-14 + k, y, -13.9 + k, y + 0.5);
      v1::UpdateMapResponse out;
      const grpc::Status st = update(api, w, &out);
      EXPECT_TRUE(st.ok()) << st.error_message();
      std::lock_guard<std::mutex> lock(mu);
      versions.insert(out.map().version());
    }
  };
  std::thread ta(writer, std::cref(api_a), -9.0), tb(writer, std::cref(api_b), 8.0);
  ta.join();
  tb.join();
  std::set<uint64_t> distinct(versions.begin(), versions.end());
  EXPECT_EQ(distinct.size(), 16u);
  EXPECT_EQ(*distinct.begin(), 3u);
  EXPECT_EQ(*distinct.rbegin(), 18u);
  EXPECT_EQ(get(api_a, id).version(), 18u);
  EXPECT_EQ(get(api_b, id).point_count(), get(api_a, id).point_count());
}

TEST_F(MapUpdateTest, OldVersionsAreKeptAsConfiguredAndDeletable) {
  test::ServerProcess server(data(), {"--map-versions-kept", "2"});
  Api api(server);
  const std::string id = upload(api, field_points());
  for (int k = 0; k < 5; ++k) {
    Update u;
    u.header.set_map(id);
    *u.header.add_remove() = box(-14 + k, 9, -13.9 + k, 9.5);
    v1::UpdateMapResponse r;
    ASSERT_TRUE(update(api, u, &r).ok());
  }
  // Version 6 is the latest; past 2 x 2 versions the oldest were folded into the map's file.
  const v1::MapInfo info = get(api, id);
  EXPECT_EQ(info.version(), 6u);
  EXPECT_EQ(info.oldest_version(), 4u);  // folded at version 5: 4 and 5 kept
  grpc::Status st;
  get(api, id + "@1", &st);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_GT(get(api, id + "@4").point_count(), info.point_count());
  // Deleting the versions before 6 leaves 6 alone, after a restart too.
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::DeleteMapRequest del;
  del.set_map(id);
  del.set_versions_before(6);
  v1::DeleteMapResponse dr;
  ASSERT_TRUE(api.stub->DeleteMap(&ctx, del, &dr).ok());
  EXPECT_EQ(dr.map().oldest_version(), 6u);
  server.stop();
  test::ServerProcess again(data());
  Api api2(again);
  const v1::MapInfo now = get(api2, id);
  EXPECT_EQ(now.version(), 6u);
  EXPECT_EQ(now.oldest_version(), 6u);
  EXPECT_EQ(now.point_count(), info.point_count());
  v1::PlanResponse p;
  ASSERT_TRUE(api2.plan(plan_request(id), &p).ok());
  EXPECT_EQ(p.map_version(), 6u);
}

}  // namespace
}  // namespace muons
