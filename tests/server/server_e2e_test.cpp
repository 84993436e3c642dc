// End to end: a real muons-server on a free loopback port, driven through its gRPC API.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <sstream>
#include <thread>

#include "../planner/test_maps.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#include "muons/vehicle_model.hpp"
#include "muons/vehicle_profile.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/random.hpp"
#include "muons/version.hpp"
#include "muons/v1/planning.grpc.pb.h"
#include "../support/dem_writer.hpp"
#include "../support/las_writer.hpp"
#include "../support/server_api.hpp"
#include "../support/server_process.hpp"

namespace muons {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// No file anywhere under dir (temporary files live in per-host subfolders).
bool no_files_under(const std::string& dir) {
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) return false;
  return true;
}

class ServerTest : public ::testing::Test {
 protected:
  test::TempDir dir;
  std::string data() const { return dir.file("data"); }
  std::string upload_field(const Api& api, const char* name = "field") {
    v1::MapInfo info;
    const grpc::Status st = api.upload(name, encoded(field_points(), CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD, &info);
    EXPECT_TRUE(st.ok()) << st.error_message();
    return info.id();
  }
};

TEST_F(ServerTest, UploadsEachFormatAndPlansOnIt) {
  test::ServerProcess server(data());
  Api api(server);
  for (auto [format, proto] : {std::pair{CloudFormat::Pcd, v1::MAP_FORMAT_PCD}, std::pair{CloudFormat::Ply, v1::MAP_FORMAT_PLY},
                               std::pair{CloudFormat::RawXyz, v1::MAP_FORMAT_XYZ}}) {
    v1::MapInfo info;
    const grpc::Status st = api.upload(std::string("field-") + cloud_format_name(format),
                                       encoded(field_points(), format, dir), proto, &info);
    ASSERT_TRUE(st.ok()) << cloud_format_name(format) << ": " << st.error_message();
    EXPECT_EQ(info.point_count(), field_points().size());
    EXPECT_EQ(info.format(), proto);
    EXPECT_NEAR(info.spacing_m(), 0.1, 0.01);
    EXPECT_NEAR(info.bounds().min_x(), -15, 1e-3);
    EXPECT_NEAR(info.bounds().max_y(), 10, 1e-3);
    EXPECT_GT(info.created().seconds(), 1700000000);
    v1::PlanResponse resp;
    ASSERT_TRUE(api.plan(plan_request(info.id()), &resp).ok());
    EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS) << resp.message();
    EXPECT_GE(resp.waypoints_size(), 3);
    EXPECT_EQ(resp.phases_size(), 3);
    EXPECT_EQ(resp.map_id(), info.id());
    EXPECT_DOUBLE_EQ(resp.parameters().r_exp_birrt(), 1.84);  // PS3
  }
  EXPECT_EQ(api.maps().size(), 3u);
  // A name works where it is unique.
  v1::PlanResponse by_name;
  ASSERT_TRUE(api.plan(plan_request("field-ply"), &by_name).ok());
  EXPECT_EQ(by_name.outcome(), v1::PLAN_OUTCOME_SUCCESS);
}

// A flat field (class 2, ground) crossed at x = 0 by a hedge 8 m long and 1.5 m tall (class 5,
// high vegetation). Keeping ground only, the plan drives straight through where the hedge
// stood; keeping everything, it goes round the hedge's ends.
TEST_F(ServerTest, UploadsLasAndPlansOnItsGroundPointsOnly) {
  PointList pts = synthetic::sample_heightfield(-15, -10, 15, 10, 0.1, [](double, double) { return 0.0; });
  std::vector<uint8_t> classes(pts.size(), 2);
  const std::size_t ground = pts.size();
  for (double x = -0.3; x <= 0.3; x += 0.1)
    for (double y = -4; y <= 4; y += 0.1)
      for (double z = 0.1; z <= 1.5; z += 0.1) {
        pts.emplace_back(x, y, z);
        classes.push_back(5);
      }
  test::write_las(dir.file("hedge.las"), pts, 6, {0, 0, 0}, classes);
  const std::string bytes = file_bytes(dir.file("hedge.las"));
  test::ServerProcess server(data());
  Api api(server);
  v1::MapHeader h;
  h.set_name("hedge");
  h.set_format(v1::MAP_FORMAT_LAS);
  v1::MapInfo all, ground_only;
  ASSERT_TRUE(api.upload(h, bytes, &all).ok());
  EXPECT_EQ(all.point_count(), pts.size());
  EXPECT_EQ(all.format(), v1::MAP_FORMAT_LAS);
  h.set_ground_only(true);
  const grpc::Status st = api.upload(h, bytes, &ground_only);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(ground_only.point_count(), ground);
  EXPECT_EQ(ground_only.not_ground_removed(), pts.size() - ground);
  // y where the path crosses x = 0.
  const auto crossing = [](const v1::PlanResponse& r) {
    for (int i = 0; i + 1 < r.waypoints_size(); ++i) {
      const auto &a = r.waypoints(i), &b = r.waypoints(i + 1);
      if ((a.x() < 0) != (b.x() < 0)) return a.y() + (b.y() - a.y()) * (0 - a.x()) / (b.x() - a.x());
    }
    return 1e9;
  };
  v1::PlanResponse through, around;
  ASSERT_TRUE(api.plan(plan_request(ground_only.id()), &through).ok());
  ASSERT_EQ(through.outcome(), v1::PLAN_OUTCOME_SUCCESS) << through.message();
  EXPECT_LT(std::abs(crossing(through)), 3.0);
  ASSERT_TRUE(api.plan(plan_request(all.id()), &around).ok());
  ASSERT_EQ(around.outcome(), v1::PLAN_OUTCOME_SUCCESS) << around.message();
  EXPECT_GT(std::abs(crossing(around)), 4.0);

  // LAZ, and ground_only where there is no classification: clear errors naming the problem.
  std::string laz = bytes;
  laz[104] = static_cast<char>(laz[104] | 0x80);
  h.set_name("compressed");
  grpc::Status bad = api.upload(h, laz, &all);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("LAZ"), std::string::npos) << bad.error_message();
  h.set_format(v1::MAP_FORMAT_PCD);
  bad = api.upload(h, encoded(field_points(), CloudFormat::Pcd, dir), &all);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("ground_only"), std::string::npos) << bad.error_message();
  EXPECT_EQ(api.maps().size(), 2u);
}

// The field in UTM coordinates (x ~ 5e5, y ~ 5e6 m): bounds, plans and assessments in the
// file's frame, at the precision of one near 0, also after a restart (the origin is stored).
TEST_F(ServerTest, UtmLasMapsPlanInTheirOwnCoordinates) {
  const double ux = 431000.5, uy = 4512000.25;
  test::write_las(dir.file("utm.las"), field_points(), 1, {ux, uy, 1200.0});
  const std::string bytes = file_bytes(dir.file("utm.las"));
  std::string id;
  v1::PlanResponse near_zero;
  {
    test::ServerProcess server(data());
    Api api(server);
    v1::MapHeader h;
    h.set_name("utm");
    h.set_format(v1::MAP_FORMAT_LAS);
    v1::MapInfo info;
    ASSERT_TRUE(api.upload(h, bytes, &info).ok());
    id = info.id();
    EXPECT_NEAR(info.bounds().min_x(), ux - 15, 0.01);
    EXPECT_NEAR(info.bounds().max_y(), uy + 10, 0.01);
    EXPECT_NEAR(info.bounds().min_z(), 1200, 0.01);
    EXPECT_NEAR(info.spacing_m(), 0.1, 0.01);
    EXPECT_EQ(info.units(), "metre, assumed (the file declares no unit)");  // the test writer declares none
    EXPECT_EQ(info.crs(), "");
    // Told the coordinates are feet, the server stores metres (0.3048 x) and says so.
    v1::MapInfo feet;
    h.set_name("utm-feet");
    h.set_units("ft");
    ASSERT_TRUE(api.upload(h, bytes, &feet).ok());
    EXPECT_EQ(feet.units(), "foot, as the request says");
    EXPECT_NEAR(feet.bounds().min_x(), 0.3048 * (ux - 15), 0.01);
    EXPECT_NEAR(feet.spacing_m(), 0.03048, 0.005);
    h.set_units("furlong");
    const grpc::Status bad = api.upload(h, bytes, &feet);
    EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(bad.error_message().find("units"), std::string::npos) << bad.error_message();
    ASSERT_TRUE(api.plan(plan_request(upload_field(api)), &near_zero).ok());
    ASSERT_EQ(near_zero.outcome(), v1::PLAN_OUTCOME_SUCCESS);
    EXPECT_EQ(WEXITSTATUS(server.stop(SIGTERM)), 0);
  }
  test::ServerProcess server(data());
  Api api(server);
  v1::PlanRequest req = plan_request(id);
  req.mutable_start()->set_x(ux - 12);
  req.mutable_start()->set_y(uy);
  req.mutable_goal()->set_x(ux + 12);
  req.mutable_goal()->set_y(uy);
  v1::PlanResponse resp;
  ASSERT_TRUE(api.plan(req, &resp).ok());
  ASSERT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS) << resp.message();
  EXPECT_NEAR(resp.path_length_m(), near_zero.path_length_m(), 0.02 * near_zero.path_length_m());
  EXPECT_NEAR(resp.waypoints(0).x(), ux - 12, 1e-6);
  EXPECT_NEAR(resp.waypoints(0).z(), 1200, 0.05);
  // The path's TA comes back in the file's coordinates too, and says what it said near zero.
  ASSERT_TRUE(resp.has_path_terrain());
  EXPECT_GT(resp.path_terrain().samples(), 24 / 0.25);
  EXPECT_NEAR(resp.path_terrain().hardest().pose().x(), ux, 12.5);
  EXPECT_NEAR(resp.path_terrain().hardest().pose().y(), uy, 10);
  EXPECT_NEAR(resp.path_terrain().hardest().pose().z(), 1200, 1.0);
  EXPECT_NEAR(resp.path_terrain().mean_ta_cost(), near_zero.path_terrain().mean_ta_cost(), 0.05);
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::AssessTerrainRequest areq;
  areq.set_map(id);
  auto* p = areq.add_poses();
  p->set_x(ux - 12);
  p->set_y(uy + 5);
  v1::AssessTerrainResponse aresp;
  ASSERT_TRUE(api.stub->AssessTerrain(&ctx, areq, &aresp).ok());
  ASSERT_EQ(aresp.assessments_size(), 1);
  EXPECT_TRUE(aresp.assessments(0).traversable()) << aresp.assessments(0).reason();
  EXPECT_NEAR(aresp.assessments(0).pose().x(), ux - 12, 1e-6);
  for (const v1::MapInfo& m : api.maps())  // the units survive the restart
    EXPECT_EQ(m.units(), m.name() == "utm-feet" ? "foot, as the request says" : "metre, assumed (the file declares no unit)") << m.name();
}

// A real survey in feet (PDAL's Autzen, ProjLinearUnits = foot): stored in metres, its unit
// and CRS named.
TEST_F(ServerTest, AutzenInFeetIsStoredInMetresWithItsUnitAndCrs) {
  const std::string path = std::string(MUONS_REALMAPS_DIR) + "/las/autzen_trim.las";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "no " << path;
  test::ServerProcess server(data());
  Api api(server);
  v1::MapHeader h;
  h.set_name("autzen");
  h.set_format(v1::MAP_FORMAT_LAS);
  v1::MapInfo info;
  const grpc::Status st = api.upload(h, file_bytes(path), &info);
  ASSERT_TRUE(st.ok()) << st.error_message();
  EXPECT_EQ(info.units(), "foot, from the file's GeoTIFF keys");
  EXPECT_NE(info.crs().find("Lambert_Conformal_Conic"), std::string::npos) << info.crs();
  EXPECT_GT(info.spacing_m(), 0.4);  // 1.8 if the feet were read as metres
  EXPECT_LT(info.spacing_m(), 0.7);
}

// Stray returns over the field: removed and counted by default, kept when the upload asks,
// and removed again when the stored map is ingested after a restart (same plan as before).
TEST_F(ServerTest, StrayReturnsAreRemovedAtIngestUnlessKept) {
  PointList pts = field_points();
  Rng rng(9);
  for (int i = 0; i < 300; ++i) {
    const double x = rng.uniform(-14, 14), y = rng.uniform(-9, 9);
    pts.emplace_back(x, y, 6.0 * std::exp(-(x * x + y * y) / 18.0) + rng.uniform(0.4, 1.5));
  }
  const std::string bytes = encoded(pts, CloudFormat::Pcd, dir);
  std::string id;
  v1::PlanResponse before;
  {
    test::ServerProcess server(data());
    Api api(server);
    v1::MapHeader h;
    h.set_name("noisy");
    h.set_format(v1::MAP_FORMAT_PCD);
    v1::MapInfo clean, kept;
    ASSERT_TRUE(api.upload(h, bytes, &clean).ok());
    EXPECT_EQ(clean.outliers_removed(), 300u);
    EXPECT_EQ(clean.point_count(), pts.size());  // stored as uploaded
    h.set_keep_outliers(true);
    ASSERT_TRUE(api.upload(h, bytes, &kept).ok());
    EXPECT_EQ(kept.outliers_removed(), 0u);
    id = clean.id();
    ASSERT_TRUE(api.plan(plan_request(id), &before).ok());
    ASSERT_EQ(before.outcome(), v1::PLAN_OUTCOME_SUCCESS);
    EXPECT_EQ(WEXITSTATUS(server.stop(SIGTERM)), 0);
  }
  test::ServerProcess server(data());
  Api api(server);
  v1::PlanResponse after;
  ASSERT_TRUE(api.plan(plan_request(id), &after).ok());
  ASSERT_EQ(after.waypoints_size(), before.waypoints_size());
  for (int i = 0; i < after.waypoints_size(); ++i) EXPECT_EQ(after.waypoints(i).y(), before.waypoints(i).y());
  for (const auto& m : api.maps()) {
    if (m.id() == id) {
      EXPECT_EQ(m.outliers_removed(), 300u);
    }
  }
}

TEST_F(ServerTest, SameSeedSamePathOverTheNetwork) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  v1::PlanResponse a, b;
  ASSERT_TRUE(api.plan(plan_request(id, "DoPC", 5), &a).ok());
  ASSERT_TRUE(api.plan(plan_request(id, "DoPC", 5), &b).ok());
  ASSERT_EQ(a.waypoints_size(), b.waypoints_size());
  for (int i = 0; i < a.waypoints_size(); ++i) EXPECT_EQ(a.waypoints(i).y(), b.waypoints(i).y());
}

TEST_F(ServerTest, APlanThatNamesNoParameterSetGetsThePapersBestPs3) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  v1::PlanRequest bare = plan_request(id, "PS3", 4);
  bare.clear_preset();
  bare.clear_vehicle_profile();  // and no profile: the default husky
  v1::PlanRequest ps3 = plan_request(id, "PS3", 4);
  ps3.clear_vehicle_profile();
  v1::PlanResponse a, b;
  const grpc::Status st = api.plan(bare, &a);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_TRUE(api.plan(ps3, &b).ok());
  ASSERT_EQ(a.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  ASSERT_EQ(a.waypoints_size(), b.waypoints_size());
  for (int i = 0; i < a.waypoints_size(); ++i) {
    EXPECT_EQ(a.waypoints(i).x(), b.waypoints(i).x());
    EXPECT_EQ(a.waypoints(i).y(), b.waypoints(i).y());
  }
  // Judged for the default profile's vehicle, which the response names.
  EXPECT_DOUBLE_EQ(a.vehicle().roughness_limit(), muons::find_builtin_profile("husky")->vehicle.roughness_limit);
  EXPECT_NE(a.vehicle().roughness_limit(), muons::find_builtin_profile("husky-paper")->vehicle.roughness_limit);
}

TEST_F(ServerTest, MapsSurviveARestartAndLoadOnDemand) {
  std::string id;
  {
    test::ServerProcess server(data());
    id = upload_field(Api(server));
    EXPECT_EQ(WEXITSTATUS(server.stop(SIGTERM)), 0);
  }
  test::ServerProcess server(data());
  Api api(server);
  const auto maps = api.maps();
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_EQ(maps[0].id(), id);
  EXPECT_FALSE(maps[0].loaded());
  v1::PlanResponse resp;
  ASSERT_TRUE(api.plan(plan_request(id), &resp).ok());
  EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  EXPECT_TRUE(api.maps()[0].loaded());
}

TEST_F(ServerTest, AKillDuringAnUploadLeavesNoPartialMap) {
  const std::string bytes = encoded(field_points(), CloudFormat::Pcd, dir);
  {
    test::ServerProcess server(data());
    Api api(server);
    grpc::ClientContext ctx;
    api.prepare(ctx);
    v1::MapInfo info;
    auto w = api.stub->UploadMap(&ctx, &info);
    v1::UploadMapRequest h;
    h.mutable_header()->set_name("interrupted");
    h.mutable_header()->set_format(v1::MAP_FORMAT_PCD);
    ASSERT_TRUE(w->Write(h));
    v1::UploadMapRequest c;
    c.set_chunk(bytes.substr(0, bytes.size() / 2));
    ASSERT_TRUE(w->Write(c));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the server has the half
    ASSERT_FALSE(no_files_under(data() + "/tmp"));
    server.stop(SIGKILL);
    EXPECT_FALSE(w->Finish().ok());
  }
  test::ServerProcess server(data());
  Api api(server);
  EXPECT_TRUE(api.maps().empty());
  EXPECT_TRUE(no_files_under(data() + "/tmp"));
  EXPECT_TRUE(fs::is_empty(data() + "/maps"));
}

TEST_F(ServerTest, ACancelledUploadLeavesNothing) {
  test::ServerProcess server(data());
  Api api(server);
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::MapInfo info;
  auto w = api.stub->UploadMap(&ctx, &info);
  v1::UploadMapRequest h;
  h.mutable_header()->set_name("cancelled");
  h.mutable_header()->set_format(v1::MAP_FORMAT_PCD);
  w->Write(h);
  v1::UploadMapRequest c;
  c.set_chunk(encoded(field_points(), CloudFormat::Pcd, dir).substr(0, 100000));
  w->Write(c);
  ctx.TryCancel();
  EXPECT_EQ(w->Finish().error_code(), grpc::StatusCode::CANCELLED);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_TRUE(api.maps().empty());
  EXPECT_TRUE(no_files_under(data() + "/tmp"));
}

TEST_F(ServerTest, ReplicasSharingADataDirectorySeeEachOthersMaps) {
  test::ServerProcess a(data()), b(data());
  Api api_a(a), api_b(b);
  const std::string id = upload_field(api_a);
  v1::PlanResponse resp;
  ASSERT_TRUE(api_b.plan(plan_request(id), &resp).ok());  // stored by a, planned on by b
  EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  ASSERT_EQ(api_b.maps().size(), 1u);
  grpc::ClientContext ctx;
  api_a.prepare(ctx);
  v1::DeleteMapRequest d;
  d.set_map(id);
  v1::DeleteMapResponse out;
  ASSERT_TRUE(api_a.stub->DeleteMap(&ctx, d, &out).ok());
  EXPECT_TRUE(api_b.maps().empty());  // deleted by a, gone for b too
}

TEST_F(ServerTest, DamagedMapFilesAreSetAsideNotServed) {
  std::string id;
  {
    test::ServerProcess server(data());
    id = upload_field(Api(server));
  }
  {  // flip a byte in the point data
    std::fstream f(data() + "/maps/" + id + ".pcd", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-100, std::ios::end);
    f.put('\x7f');
  }
  test::ServerProcess server(data());
  Api api(server);
  EXPECT_TRUE(api.maps().empty());
  EXPECT_FALSE(fs::is_empty(data() + "/damaged"));
  std::ifstream log(server.log_path());
  std::stringstream ss;
  ss << log.rdbuf();
  EXPECT_NE(ss.str().find("damaged map file set aside"), std::string::npos);
}

// Vehicle profiles: husky is what a request without one gets; operators' profiles are
// validated field by field, survive a restart and are named in plans; unknown names list the
// known ones; built-ins cannot be replaced or deleted.
TEST_F(ServerTest, VehicleProfilesOverTheNetwork) {
  std::string id;
  {
    test::ServerProcess server(data());
    Api api(server);
    id = upload_field(api);
    grpc::ClientContext lctx;
    api.prepare(lctx);
    v1::ListVehicleProfilesResponse list;
    ASSERT_TRUE(api.stub->ListVehicleProfiles(&lctx, {}, &list).ok());
    ASSERT_EQ(list.profiles_size(), 2);
    EXPECT_EQ(list.profiles(0).name(), "husky");
    EXPECT_TRUE(list.profiles(0).builtin());
    EXPECT_EQ(list.profiles(1).name(), "husky-paper");
    EXPECT_DOUBLE_EQ(list.profiles(1).vehicle().roughness_limit(), VehicleModel{}.roughness_limit);
    EXPECT_TRUE(list.profiles(0).planner().birrt_scale_with_map());   // the measured planner's cap grows
    EXPECT_FALSE(list.profiles(1).planner().birrt_scale_with_map());  // the paper's does not

    // No profile named: husky, its measured planner (refined) on its measured limits.
    v1::PlanRequest req = plan_request(id);
    req.clear_vehicle_profile();
    v1::PlanResponse by_default, named;
    ASSERT_TRUE(api.plan(req, &by_default).ok());
    ASSERT_EQ(by_default.outcome(), v1::PLAN_OUTCOME_SUCCESS) << by_default.message();
    ASSERT_EQ(by_default.phases_size(), 4);
    EXPECT_EQ(by_default.phases(3).name(), "refine");
    req.set_vehicle_profile("husky");
    ASSERT_TRUE(api.plan(req, &named).ok());
    EXPECT_EQ(named.path_length_m(), by_default.path_length_m());  // work-bounded: the same path
    // A single field overrides the profile's: no refinement.
    req.set_refine_evaluations(0);
    v1::PlanResponse unrefined;
    ASSERT_TRUE(api.plan(req, &unrefined).ok());
    EXPECT_EQ(unrefined.phases_size(), 3);

    v1::PutVehicleProfileRequest put;
    put.mutable_profile()->set_name("cart");
    put.mutable_profile()->mutable_vehicle()->set_width(0.5);
    put.mutable_profile()->mutable_vehicle()->set_roughness_limit(0.1);
    put.mutable_profile()->mutable_planner()->set_w_terrain(1.5);
    put.mutable_profile()->mutable_vehicle()->set_slide_per_roll(2.5);
    v1::VehicleProfile stored;
    grpc::ClientContext pctx;
    api.prepare(pctx);
    ASSERT_TRUE(api.stub->PutVehicleProfile(&pctx, put, &stored).ok());
    EXPECT_DOUBLE_EQ(stored.vehicle().width(), 0.5);
    EXPECT_DOUBLE_EQ(stored.vehicle().length(), VehicleModel{}.length);   // unset: the paper's vehicle
    EXPECT_TRUE(stored.planner().partial_extensions());                  // unset: the measured planner
    EXPECT_DOUBLE_EQ(stored.planner().w_terrain(), 1.5);
    EXPECT_DOUBLE_EQ(stored.vehicle().slide_per_roll(), 2.5);
    EXPECT_TRUE(stored.planner().birrt_scale_with_map());
    const auto refused_put = [&](const std::function<void(v1::VehicleProfile&)>& edit, const std::string& field) {
      v1::PutVehicleProfileRequest bad = put;
      edit(*bad.mutable_profile());
      grpc::ClientContext ctx;
      api.prepare(ctx);
      v1::VehicleProfile out;
      const grpc::Status st = api.stub->PutVehicleProfile(&ctx, bad, &out);
      EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
      EXPECT_EQ(st.error_message().rfind(field + ":", 0), 0u) << field << " / " << st.error_message();
    };
    refused_put([](v1::VehicleProfile& p) { p.mutable_vehicle()->set_roll_limit(2); }, "profile.vehicle.roll_limit");
    refused_put([](v1::VehicleProfile& p) { p.mutable_planner()->set_birrt_max_iterations(-5); },
                "profile.planner.birrt_max_iterations");
    refused_put([](v1::VehicleProfile& p) { p.mutable_planner()->set_w_terrain(-1); }, "profile.planner.w_terrain");
    refused_put([](v1::VehicleProfile& p) { p.mutable_planner()->set_birrt_focus_iterations(-1); },
                "profile.planner.birrt_focus_iterations");
    refused_put([](v1::VehicleProfile& p) { p.mutable_vehicle()->set_slide_per_roll(-1); }, "profile.vehicle.slide_per_roll");
    refused_put([](v1::VehicleProfile& p) { p.set_name("Cart!"); }, "profile.name");
    refused_put([](v1::VehicleProfile& p) { p.set_name("husky"); }, "profile.name");
  }
  // After a restart the profile is still there and plans name it.
  test::ServerProcess server(data());
  Api api(server);
  v1::PlanRequest req = plan_request(id);
  req.set_vehicle_profile("cart");
  v1::PlanResponse cart;
  ASSERT_TRUE(api.plan(req, &cart).ok());
  EXPECT_EQ(cart.outcome(), v1::PLAN_OUTCOME_SUCCESS) << cart.message();
  req.set_vehicle_profile("nosuch");
  v1::PlanResponse none;
  const grpc::Status unknown = api.plan(req, &none);
  EXPECT_EQ(unknown.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(unknown.error_message().find("vehicle_profile: unknown vehicle profile \"nosuch\" (known: husky, husky-paper, cart)"),
            std::string::npos) << unknown.error_message();
  v1::AssessTerrainRequest assess;
  assess.set_map(id);
  assess.set_vehicle_profile("nosuch");
  assess.add_poses()->set_x(0);
  grpc::ClientContext actx;
  api.prepare(actx);
  v1::AssessTerrainResponse aout;
  EXPECT_EQ(api.stub->AssessTerrain(&actx, assess, &aout).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  for (const char* name : {"cart", "cart", "husky"}) {
    v1::DeleteVehicleProfileRequest d;
    d.set_name(name);
    grpc::ClientContext ctx;
    api.prepare(ctx);
    v1::DeleteVehicleProfileResponse out;
    const grpc::StatusCode code = api.stub->DeleteVehicleProfile(&ctx, d, &out).error_code();
    static int n = 0;
    EXPECT_EQ(code, n == 0 ? grpc::StatusCode::OK : n == 1 ? grpc::StatusCode::NOT_FOUND : grpc::StatusCode::INVALID_ARGUMENT)
        << name << " " << n;
    ++n;
  }
}

TEST_F(ServerTest, GoalToleranceAndStartFootprintOverTheNetwork) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  v1::PlanRequest req = plan_request(id);
  req.mutable_goal()->set_x(14.95);  // the footprint hangs over the map's edge: a hole
  v1::PlanResponse refused;
  ASSERT_TRUE(api.plan(req, &refused).ok());
  EXPECT_EQ(refused.outcome(), v1::PLAN_OUTCOME_GOAL_UNTRAVERSABLE);
  EXPECT_EQ(refused.goal_assessment().reason(), "hole");
  EXPECT_FALSE(refused.has_goal_substitute());
  req.set_goal_tolerance_m(1.5);
  v1::PlanResponse resp;
  ASSERT_TRUE(api.plan(req, &resp).ok());
  ASSERT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS) << resp.message();
  ASSERT_TRUE(resp.has_goal_substitute());
  EXPECT_EQ(resp.goal_assessment().reason(), "hole");
  EXPECT_FALSE(resp.goal_assessment().traversable());
  EXPECT_LT(resp.goal_substitute().x(), 14.95);
  EXPECT_LE(std::hypot(resp.goal_substitute().x() - 14.95, resp.goal_substitute().y()), 1.5 + 1e-9);
  const auto& last = resp.waypoints(resp.waypoints_size() - 1);
  EXPECT_DOUBLE_EQ(last.x(), resp.goal_substitute().x());
  EXPECT_DOUBLE_EQ(last.y(), resp.goal_substitute().y());
  EXPECT_TRUE(resp.start_assessment().traversable());
  EXPECT_FALSE(resp.start_forgiven());

  // A start over the edge is refused unless the request lets its footprint pass.
  v1::PlanRequest from_edge = plan_request(id);
  from_edge.mutable_start()->set_x(-14.9);
  v1::PlanResponse no, yes;
  ASSERT_TRUE(api.plan(from_edge, &no).ok());
  EXPECT_EQ(no.outcome(), v1::PLAN_OUTCOME_START_UNTRAVERSABLE);
  from_edge.set_allow_untraversable_start(true);
  ASSERT_TRUE(api.plan(from_edge, &yes).ok());
  EXPECT_EQ(yes.outcome(), v1::PLAN_OUTCOME_SUCCESS) << yes.message();
  EXPECT_TRUE(yes.start_forgiven());
  EXPECT_EQ(yes.start_assessment().reason(), "hole");

  req.set_goal_tolerance_m(-1);
  v1::PlanResponse bad;
  const grpc::Status st = api.plan(req, &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("goal_tolerance_m"), std::string::npos) << st.error_message();
}

TEST_F(ServerTest, NoPathWithinTheMarginSearchesAgainAtTheCapability) {
  test::ServerProcess server(data());
  Api api(server);
  // A 0.15 m step across the whole map: rougher than a 0.12 m limit, within the paper's 0.19.
  const PointList step = synthetic::sample_heightfield(-10, -5, 10, 5, 0.1, [](double x, double) { return x > 0 ? 0.15 : 0.0; });
  v1::MapInfo info;
  ASSERT_TRUE(api.upload("step", encoded(step, CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD, &info).ok());
  v1::PlanRequest req = plan_request(info.id());  // husky-paper: no capability of its own
  req.mutable_start()->set_x(-7);
  req.mutable_goal()->set_x(7);
  req.set_birrt_max_iterations(3000);  // the step blocks every way within 0.12 m: a NO_PATH soon
  req.mutable_vehicle()->set_roughness_limit(0.12);
  v1::PlanResponse once;
  ASSERT_TRUE(api.plan(req, &once).ok());
  EXPECT_EQ(once.outcome(), v1::PLAN_OUTCOME_NO_PATH) << once.message();
  EXPECT_FALSE(once.at_capability());

  req.mutable_capability()->set_roughness_limit(0.19);  // the request's own capability
  v1::PlanResponse resp;
  ASSERT_TRUE(api.plan(req, &resp).ok());
  ASSERT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS) << resp.message();
  EXPECT_TRUE(resp.at_capability());
  EXPECT_DOUBLE_EQ(resp.vehicle().roughness_limit(), 0.19) << "judged at the capability";
  EXPECT_NE(resp.message().find("searched again at its capability"), std::string::npos) << resp.message();

  // The caller can say no, and then the first search's NO_PATH stands.
  req.set_search_at_capability(false);
  v1::PlanResponse strict;
  ASSERT_TRUE(api.plan(req, &strict).ok());
  EXPECT_EQ(strict.outcome(), v1::PLAN_OUTCOME_NO_PATH) << strict.message();
  EXPECT_FALSE(strict.at_capability());
  EXPECT_DOUBLE_EQ(strict.vehicle().roughness_limit(), 0.12);

  // husky's own capability: a roughness limit the request sets holds in both searches.
  v1::PlanRequest husky = req;
  husky.clear_search_at_capability();
  husky.clear_capability();
  husky.set_vehicle_profile("husky");
  v1::PlanResponse pinned;
  ASSERT_TRUE(api.plan(husky, &pinned).ok());
  EXPECT_EQ(pinned.outcome(), v1::PLAN_OUTCOME_NO_PATH) << pinned.message();
  EXPECT_TRUE(pinned.at_capability()) << "its clearance and pitch are looser at the capability";
  EXPECT_DOUBLE_EQ(pinned.vehicle().roughness_limit(), 0.12);

  // A profile without a capability cannot be told to search at one; a tighter one is refused.
  v1::PlanRequest paper = req;
  paper.clear_capability();
  paper.set_search_at_capability(true);
  v1::PlanResponse bad;
  grpc::Status st = api.plan(paper, &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("search_at_capability"), std::string::npos) << st.error_message();
  paper.clear_search_at_capability();
  paper.mutable_capability()->set_roughness_limit(0.1);
  st = api.plan(paper, &bad);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("capability.roughness_limit"), std::string::npos) << st.error_message();

  // Profiles carry it: husky's is listed.
  v1::ListVehicleProfilesResponse profiles;
  grpc::ClientContext ctx;
  api.prepare(ctx);
  ASSERT_TRUE(api.stub->ListVehicleProfiles(&ctx, {}, &profiles).ok());
  const VehicleProfile* builtin = find_builtin_profile("husky");
  bool listed = false;
  for (const auto& p : profiles.profiles())
    if (p.name() == "husky") listed = p.has_capability() && p.capability().roughness_limit() == builtin->capability->roughness_limit;
  EXPECT_TRUE(listed);
}

TEST_F(ServerTest, KeepOutZonesOverTheNetwork) {
  test::ServerProcess server(data());
  Api api(server);
  const PointList flat = synthetic::sample_heightfield(-15, -8, 15, 8, 0.1, [](double, double) { return 0.0; });
  v1::MapInfo info;
  ASSERT_TRUE(api.upload("flat", encoded(flat, CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD, &info).ok());
  v1::PlanRequest req = plan_request(info.id());
  req.set_vehicle_profile("husky");
  // The zone's distance to the path's nearest point (m).
  const auto clearance = [](const v1::PlanResponse& r) {
    double least = 1e9;
    for (int i = 0; i + 1 < r.waypoints_size(); ++i) {
      const auto &a = r.waypoints(i), &b = r.waypoints(i + 1);
      for (int k = 0; k <= 100; ++k) least = std::min(least, std::hypot(a.x() + (b.x() - a.x()) * k / 100, a.y() + (b.y() - a.y()) * k / 100));
    }
    return least;
  };
  v1::PlanResponse free;
  ASSERT_TRUE(api.plan(req, &free).ok());
  ASSERT_EQ(free.outcome(), v1::PLAN_OUTCOME_SUCCESS) << free.message();
  EXPECT_LT(clearance(free), 0.5) << "on flat ground the path runs straight over the origin";

  v1::KeepOutZone* zone = req.add_keep_out();
  zone->set_radius(2.5);
  v1::PlanResponse around;
  ASSERT_TRUE(api.plan(req, &around).ok());
  ASSERT_EQ(around.outcome(), v1::PLAN_OUTCOME_SUCCESS) << around.message();
  EXPECT_GT(clearance(around), 2.5) << "no waypoint or edge inside the zone";

  // A row of zones across the whole map: NO_PATH, and the frontier names what blocked the
  // trees' steps, keep_out first, most frequent first.
  v1::PlanRequest walled = req;
  walled.clear_keep_out();
  for (int y = -8; y <= 8; y += 2) {
    v1::KeepOutZone* z = walled.add_keep_out();
    z->set_y(y);
    z->set_radius(1.5);
  }
  walled.set_birrt_max_iterations(2000);
  v1::PlanResponse blocked;
  ASSERT_TRUE(api.plan(walled, &blocked).ok());
  EXPECT_EQ(blocked.outcome(), v1::PLAN_OUTCOME_NO_PATH) << blocked.message();
  ASSERT_TRUE(blocked.has_frontier());
  ASSERT_GT(blocked.frontier().blocked_by_size(), 0);
  EXPECT_EQ(blocked.frontier().blocked_by(0).reason(), "keep_out");
  for (int i = 0; i < blocked.frontier().blocked_by_size(); ++i) {
    EXPECT_GT(blocked.frontier().blocked_by(i).count(), 0);
    if (i > 0) {
      EXPECT_LE(blocked.frontier().blocked_by(i).count(), blocked.frontier().blocked_by(i - 1).count());
    }
  }

  // Refused naming the zone: one that holds the goal, a radius of 0, too many zones.
  const auto refused = [&](const v1::PlanRequest& r, const std::string& field) {
    v1::PlanResponse resp;
    const grpc::Status st = api.plan(r, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
    EXPECT_NE(st.error_message().find(field), std::string::npos) << st.error_message();
  };
  v1::PlanRequest at_goal = req;
  at_goal.mutable_keep_out(0)->set_x(12);
  refused(at_goal, "keep_out[0]: holds the goal");
  v1::PlanRequest no_radius = req;
  no_radius.add_keep_out()->set_x(5);
  refused(no_radius, "keep_out[1].radius");
  v1::PlanRequest many = req;
  for (int i = 0; i < 1001; ++i) {
    v1::KeepOutZone* z = many.add_keep_out();
    z->set_y(7);
    z->set_radius(0.1);
  }
  refused(many, "keep_out: at most 1000 zones");
}

TEST_F(ServerTest, BirrtIterationCapRefineTimeAndTrackingMarginOverTheNetwork) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  const v1::PlanRequest base = plan_request(id);
  // INVALID_ARGUMENT, naming the field, for a request with `bad` set.
  const auto refused = [&](const std::function<void(v1::PlanRequest&)>& bad, const std::string& field) {
    v1::PlanRequest r = base;
    bad(r);
    v1::PlanResponse resp;
    const grpc::Status st = api.plan(r, &resp);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << field;
    EXPECT_NE(st.error_message().find(field), std::string::npos) << st.error_message();
  };
  v1::PlanRequest req = base;
  v1::PlanResponse normal;
  ASSERT_TRUE(api.plan(req, &normal).ok());
  ASSERT_EQ(normal.outcome(), v1::PLAN_OUTCOME_SUCCESS) << normal.message();
  ASSERT_GT(normal.phases(0).iterations(), 1);
  // A cap below what this plan needs ends it NO_PATH, saying so; the default is 20,000.
  req.set_birrt_max_iterations(1);
  v1::PlanResponse capped;
  ASSERT_TRUE(api.plan(req, &capped).ok());
  EXPECT_EQ(capped.outcome(), v1::PLAN_OUTCOME_NO_PATH);
  EXPECT_NE(capped.message().find("within 1 iterations"), std::string::npos) << capped.message();
  // It says where the search stopped: each tree's vertex nearest the other end, in the map's frame.
  ASSERT_TRUE(capped.has_frontier());
  const auto& f = capped.frontier();
  EXPECT_NEAR(f.distance_to_goal_m(),
              std::hypot(f.nearest_to_goal().x() - req.goal().x(), f.nearest_to_goal().y() - req.goal().y()), 1e-6);
  EXPECT_GE(f.start_tree_vertices(), 1);
  EXPECT_GE(f.goal_tree_vertices(), 1);
  EXPECT_GT(f.gap_m(), 0);
  EXPECT_NEAR(std::hypot(f.gap_goal().x() - f.gap_start().x(), f.gap_goal().y() - f.gap_start().y()), f.gap_m(), 1e-6)
      << "gap_start and gap_goal are the two vertices gap_m apart";
  EXPECT_FALSE(normal.has_frontier());
  req.set_birrt_max_iterations(200000);
  v1::PlanResponse roomy;
  ASSERT_TRUE(api.plan(req, &roomy).ok());
  EXPECT_EQ(roomy.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  EXPECT_EQ(roomy.phases(0).iterations(), normal.phases(0).iterations());  // same draws, same path
  refused([](v1::PlanRequest& r) { r.set_birrt_max_iterations(-1); }, "birrt_max_iterations");
  refused([](v1::PlanRequest& r) { r.set_birrt_max_iterations(1000001); }, "birrt_max_iterations");
  refused([](v1::PlanRequest& r) { r.set_birrt_focus_iterations(-1); }, "birrt_focus_iterations");
  refused([](v1::PlanRequest& r) { r.set_birrt_focus_iterations(1000001); }, "birrt_focus_iterations");
  // A refinement time adds the phase after the paper's three.
  req = base;
  req.set_refine_time_s(0.2);
  v1::PlanResponse refined;
  ASSERT_TRUE(api.plan(req, &refined).ok());
  ASSERT_EQ(refined.outcome(), v1::PLAN_OUTCOME_SUCCESS) << refined.message();
  ASSERT_EQ(refined.phases_size(), 4);
  EXPECT_EQ(refined.phases(3).name(), "refine");
  EXPECT_LE(refined.path_length_m(), normal.path_length_m() + 1e-6);
  refused([](v1::PlanRequest& r) { r.set_refine_time_s(-1); }, "refine_time_s");
  refused([](v1::PlanRequest& r) { r.set_refine_time_s(4000); }, "refine_time_s");
  // A work bound instead: the refinement ends after that many TA evaluations, twice the same path.
  req.set_refine_time_s(0);
  req.set_refine_evaluations(5000);
  v1::PlanResponse worked, again;
  ASSERT_TRUE(api.plan(req, &worked).ok());
  ASSERT_TRUE(api.plan(req, &again).ok());
  ASSERT_EQ(worked.outcome(), v1::PLAN_OUTCOME_SUCCESS) << worked.message();
  ASSERT_EQ(worked.phases_size(), 4);
  EXPECT_TRUE(worked.phases(3).exit() == "work" || worked.phases(3).exit() == "converged") << worked.phases(3).exit();
  EXPECT_GE(worked.phases(3).ta_evaluations(), worked.phases(3).exit() == "work" ? 5000u : 0u);
  EXPECT_EQ(worked.path_length_m(), again.path_length_m());
  EXPECT_EQ(worked.waypoints_size(), again.waypoints_size());
  refused([](v1::PlanRequest& r) { r.set_refine_evaluations(-1); }, "refine_evaluations");
  refused([](v1::PlanRequest& r) { r.set_refine_evaluations(2000000000); }, "refine_evaluations");
  req.set_refine_evaluations(0);
  req.set_refine_time_s(0.2);
  // The refinement's turn cost is accepted (its effect is the planner tests'), a bad one refused.
  req.set_w_turn(2);
  v1::PlanResponse costed;
  ASSERT_TRUE(api.plan(req, &costed).ok());
  ASSERT_EQ(costed.outcome(), v1::PLAN_OUTCOME_SUCCESS) << costed.message();
  ASSERT_EQ(costed.phases_size(), 4);
  EXPECT_EQ(costed.phases(3).name(), "refine");
  refused([](v1::PlanRequest& r) { r.set_w_turn(-1); }, "w_turn");
  refused([](v1::PlanRequest& r) { r.set_w_turn(101); }, "w_turn");
  // So is its terrain cost: a work-bounded refinement that weighs TA's cost (same seed, same path).
  req.set_w_turn(0);
  req.set_refine_time_s(0);
  req.set_refine_evaluations(5000);
  req.set_w_terrain(2);
  v1::PlanResponse gentle, gentle_again;
  ASSERT_TRUE(api.plan(req, &gentle).ok());
  ASSERT_TRUE(api.plan(req, &gentle_again).ok());
  ASSERT_EQ(gentle.outcome(), v1::PLAN_OUTCOME_SUCCESS) << gentle.message();
  ASSERT_EQ(gentle.phases_size(), 4);
  EXPECT_EQ(gentle.path_length_m(), gentle_again.path_length_m());
  refused([](v1::PlanRequest& r) { r.set_w_terrain(-1); }, "w_terrain");
  refused([](v1::PlanRequest& r) { r.set_w_terrain(101); }, "w_terrain");
  // A tracking margin is part of the vehicle: assessed, and refused when negative.
  req = base;
  req.mutable_vehicle()->set_tracking_margin(0.2);
  v1::PlanResponse tracked;
  ASSERT_TRUE(api.plan(req, &tracked).ok());
  EXPECT_EQ(tracked.outcome(), v1::PLAN_OUTCOME_SUCCESS) << tracked.message();
  // The response names the vehicle the plan was judged for: the profile's, with the override.
  const muons::VehicleModel& paper = muons::find_builtin_profile("husky-paper")->vehicle;  // base names it
  ASSERT_TRUE(tracked.has_vehicle());
  EXPECT_DOUBLE_EQ(tracked.vehicle().tracking_margin(), 0.2);
  EXPECT_DOUBLE_EQ(tracked.vehicle().roughness_limit(), paper.roughness_limit);
  EXPECT_DOUBLE_EQ(tracked.vehicle().pitch_min(), paper.pitch_min);
  EXPECT_DOUBLE_EQ(tracked.vehicle().length(), paper.length);
  refused([](v1::PlanRequest& r) { r.mutable_vehicle()->set_tracking_margin(-0.2); }, "vehicle.tracking_margin");
  // So is a drift margin.
  req = base;
  req.mutable_vehicle()->set_drift_margin(0.3);
  v1::PlanResponse drifting;
  ASSERT_TRUE(api.plan(req, &drifting).ok());
  EXPECT_EQ(drifting.outcome(), v1::PLAN_OUTCOME_SUCCESS) << drifting.message();
  refused([](v1::PlanRequest& r) { r.mutable_vehicle()->set_drift_margin(-0.3); }, "vehicle.drift_margin");
  // And the rough-climb criterion's figures: accepted, and refused naming the field.
  req = base;
  req.mutable_vehicle()->set_rough_climb_base(0.7);
  req.mutable_vehicle()->set_rough_climb_loss(2);
  v1::PlanResponse climbing;
  ASSERT_TRUE(api.plan(req, &climbing).ok());
  EXPECT_EQ(climbing.outcome(), v1::PLAN_OUTCOME_SUCCESS) << climbing.message();
  refused([](v1::PlanRequest& r) { r.mutable_vehicle()->set_rough_climb_base(2); }, "vehicle.rough_climb_base");
  refused([](v1::PlanRequest& r) {
    r.mutable_vehicle()->set_rough_climb_base(0.5);
    r.mutable_vehicle()->set_rough_climb_loss(-1);
  }, "vehicle.rough_climb_loss");
  // A TA cost limit below the hardest sample of the plan without one: the path keeps under it.
  v1::PlanResponse free_path;
  ASSERT_TRUE(api.plan(base, &free_path).ok());
  ASSERT_TRUE(free_path.has_path_terrain());
  const double limit = 0.8 * free_path.path_terrain().max_ta_cost();
  req = base;
  req.mutable_vehicle()->set_ta_cost_limit(limit);
  v1::PlanResponse limited;
  ASSERT_TRUE(api.plan(req, &limited).ok());
  ASSERT_EQ(limited.outcome(), v1::PLAN_OUTCOME_SUCCESS) << limited.message();
  EXPECT_LE(limited.path_terrain().max_ta_cost(), limit);
  refused([](v1::PlanRequest& r) { r.mutable_vehicle()->set_ta_cost_limit(1.5); }, "vehicle.ta_cost_limit");
}

TEST_F(ServerTest, BadInputGetsAClearErrorAndStoredMapsStayIntact) {
  test::ServerProcess server(data(), {"--max-upload-bytes", "1000000", "--max-points", "70000"});
  Api api(server);
  const std::string good = upload_field(api);
  const std::string pcd = encoded(field_points(), CloudFormat::Pcd, dir);
  const auto upload_error = [&](const std::string& bytes, v1::MapFormat format, bool drop = false) {
    v1::MapInfo info;
    return api.upload("bad", bytes, format, &info, drop);
  };
  struct Case {
    const char* what;
    grpc::Status st;
    grpc::StatusCode code;
    const char* text;
  };
  PointList with_nan(field_points().begin(), field_points().begin() + 5000);
  with_nan[10].x() = NAN;
  const std::string nan_pcd = encoded(with_nan, CloudFormat::Pcd, dir);
  std::string lie = pcd;
  lie.replace(lie.find("POINTS"), 6, "POINTZ");
  PointList big = synthetic::sample_heightfield(0, 0, 40, 40, 0.1, [](double, double) { return 0.0; });
  PointList far_point(field_points().begin(), field_points().begin() + 5000);
  far_point.emplace_back(1e30f, 0.0f, 0.0f);
  const std::string word_pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                               "POINTS 2\nDATA ascii\n1 2 3\nabc.0158 5 6\n";
  const Case cases[] = {
      {"truncated", upload_error(pcd.substr(0, pcd.size() - 1000), v1::MAP_FORMAT_PCD), grpc::StatusCode::INVALID_ARGUMENT, "truncated"},
      {"header lies", upload_error(lie, v1::MAP_FORMAT_PCD), grpc::StatusCode::INVALID_ARGUMENT, "no points line"},
      {"non-finite", upload_error(nan_pcd, v1::MAP_FORMAT_PCD), grpc::StatusCode::INVALID_ARGUMENT, "non-finite"},
      {"unknown format", upload_error(pcd, v1::MAP_FORMAT_UNSPECIFIED), grpc::StatusCode::INVALID_ARGUMENT, "header.format"},
      {"empty map", upload_error("", v1::MAP_FORMAT_PCD), grpc::StatusCode::INVALID_ARGUMENT, "empty"},
      {"odd xyz", upload_error(std::string(1201, 'x'), v1::MAP_FORMAT_XYZ), grpc::StatusCode::INVALID_ARGUMENT, "multiple of 12"},
      {"one spot", upload_error(encoded(PointList(5000, Point(1, 2, 3)), CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD),
       grpc::StatusCode::INVALID_ARGUMENT, "at one spot"},
      {"a point at 1e30 m", upload_error(encoded(far_point, CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD),
       grpc::StatusCode::INVALID_ARGUMENT, "m limit"},
      {"not a number", upload_error(word_pcd, v1::MAP_FORMAT_PCD), grpc::StatusCode::INVALID_ARGUMENT, "'abc.0158' is not a number"},
      {"too large", upload_error(encoded(big, CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD), grpc::StatusCode::RESOURCE_EXHAUSTED, "larger than"},
      {"too many points", upload_error(encoded(big, CloudFormat::RawXyz, dir).substr(0, 75000 * 12), v1::MAP_FORMAT_XYZ),
       grpc::StatusCode::RESOURCE_EXHAUSTED, "points"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(c.st.error_code(), c.code) << c.what << ": " << c.st.error_message();
    EXPECT_NE(c.st.error_message().find(c.text), std::string::npos) << c.what << ": " << c.st.error_message();
  }
  v1::MapInfo dropped;
  ASSERT_TRUE(api.upload("dropped", nan_pcd, v1::MAP_FORMAT_PCD, &dropped, true).ok());
  EXPECT_EQ(dropped.non_finite_removed(), 1u);
  EXPECT_EQ(dropped.point_count(), 4999u);

  {  // a header-less stream and an oversized chunk
    grpc::ClientContext ctx;
    api.prepare(ctx);
    v1::MapInfo info;
    auto w = api.stub->UploadMap(&ctx, &info);
    v1::UploadMapRequest c;
    c.set_chunk("abc");
    w->Write(c);
    w->WritesDone();
    const grpc::Status st = w->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("header"), std::string::npos);
  }
  {
    v1::MapInfo info;
    const grpc::Status st = api.upload("big-chunk", encoded(big, CloudFormat::Pcd, dir), v1::MAP_FORMAT_PCD, &info, false, 1500000);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(st.error_message().find("1 MiB"), std::string::npos) << st.error_message();
  }
  // Planning requests.
  const auto plan_error = [&](v1::PlanRequest r) {
    v1::PlanResponse resp;
    return api.plan(r, &resp);
  };
  v1::PlanRequest r = plan_request("nosuch");
  EXPECT_EQ(plan_error(r).error_code(), grpc::StatusCode::NOT_FOUND);
  r = plan_request(good, "PS99");
  EXPECT_NE(plan_error(r).error_message().find("preset: unknown parameter set"), std::string::npos);
  r = slow_request(good);
  r.mutable_values()->set_alpha(2);
  EXPECT_NE(plan_error(r).error_message().find("values.alpha"), std::string::npos);
  r = plan_request(good);  // (no preset at all is PS3: APlanThatNamesNoParameterSetGetsThePapersBestPs3)
  r.mutable_start()->set_x(NAN);
  EXPECT_NE(plan_error(r).error_message().find("start.x"), std::string::npos);
  r = plan_request(good);
  r.mutable_vehicle()->set_width(-1);
  EXPECT_NE(plan_error(r).error_message().find("vehicle.width"), std::string::npos);
  r = plan_request(good);
  r.clear_goal();
  EXPECT_EQ(plan_error(r).error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  r = plan_request(good);
  r.set_time_budget_s(1e12);  // its deadline once overflowed the clock: TIMED_OUT at once
  EXPECT_NE(plan_error(r).error_message().find("time_budget_s: must be a finite number in [0, 86400]"), std::string::npos);
  {
    grpc::ClientContext ctx;
    api.prepare(ctx);
    v1::DeleteMapRequest d;
    d.set_map("nosuch");
    v1::DeleteMapResponse out;
    EXPECT_EQ(api.stub->DeleteMap(&ctx, d, &out).error_code(), grpc::StatusCode::NOT_FOUND);
  }
  // A planning failure is an outcome, not an error.
  r = plan_request(good);
  r.mutable_start()->set_x(-3);  // on the hill's steep flank
  v1::PlanResponse resp;
  ASSERT_TRUE(api.plan(r, &resp).ok());
  EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_START_UNTRAVERSABLE);

  // Nothing stored was lost: the good map is still there and plans.
  const auto maps = api.maps();
  ASSERT_EQ(maps.size(), 2u);
  ASSERT_TRUE(api.plan(plan_request(good), &resp).ok());
  EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS);
  EXPECT_TRUE(no_files_under(data() + "/tmp"));
}

TEST_F(ServerTest, DeadlineAndCancellationStopPlanningWithin50ms) {
  // One worker and no queue: a plan is admitted only once the previous one has stopped.
  test::ServerProcess server(data(), {"--workers", "1", "--queue", "0"});
  Api api(server);
  const std::string id = upload_field(api);
  v1::PlanResponse resp;
  const auto t0 = Clock::now();
  const grpc::Status st = api.plan(slow_request(id), &resp, 0.3);
  // The planner stops at the deadline; its reply (TIMED_OUT) may still beat the client's own
  // clock when the machine is loaded: either answer says planning stopped.
  if (st.ok()) {
    EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_TIMED_OUT);
  } else {
    EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  }
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 1.0);
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(api.plan(plan_request(id), &resp).ok()) << "the worker is still busy with the expired plan";

  grpc::ClientContext ctx;
  api.prepare(ctx);
  std::promise<grpc::Status> done;
  std::thread t([&] {
    v1::PlanResponse r;
    done.set_value(api.stub->Plan(&ctx, slow_request(id), &r));
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ctx.TryCancel();
  EXPECT_EQ(done.get_future().get().error_code(), grpc::StatusCode::CANCELLED);
  t.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const grpc::Status after = api.plan(plan_request(id), &resp);
  EXPECT_TRUE(after.ok()) << after.error_message();

  // The request's own time budget is an outcome with the best path so far.
  v1::PlanRequest budget = slow_request(id);
  budget.set_time_budget_s(0.2);
  ASSERT_TRUE(api.plan(budget, &resp).ok());
  EXPECT_EQ(resp.outcome(), v1::PLAN_OUTCOME_TIMED_OUT);
  EXPECT_LT(resp.planning_time_ms(), 250);
  EXPECT_GE(resp.waypoints_size(), 2);
}

TEST_F(ServerTest, AFullPoolAnswersResourceExhaustedAtOnce) {
  test::ServerProcess server(data(), {"--workers", "1", "--queue", "1"});
  Api api(server);
  const std::string id = upload_field(api);
  std::vector<std::future<std::pair<grpc::Status, double>>> calls;
  for (int i = 0; i < 6; ++i) {
    calls.push_back(std::async(std::launch::async, [&] {
      const auto t0 = Clock::now();
      v1::PlanResponse r;
      const grpc::Status st = api.plan(slow_request(id), &r, 1.5);
      return std::pair{st, std::chrono::duration<double>(Clock::now() - t0).count()};
    }));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  int exhausted = 0, expired = 0;
  for (auto& c : calls) {
    auto [st, seconds] = c.get();
    if (st.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++exhausted;
      EXPECT_LT(seconds, 0.5) << "a full pool must answer at once";
      EXPECT_NE(st.error_message().find("pool full"), std::string::npos);
    } else {
      EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << st.error_message();
      ++expired;
    }
  }
  EXPECT_EQ(exhausted, 4);  // one running, one queued
  EXPECT_EQ(expired, 2);
  // Still healthy afterwards, once the expired plans have let go of their places: the server
  // notices a deadline a little after the client does, more so on a loaded machine.
  v1::PlanResponse r;
  grpc::Status after = api.plan(plan_request(id), &r);
  for (int retry = 0; retry < 40 && after.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED; ++retry) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    after = api.plan(plan_request(id), &r);
  }
  ASSERT_TRUE(after.ok()) << after.error_message();
}

// Waiting plans start in arrival order, and one that could not start before its deadline
// (at recent plan times) is told so at once instead of waiting for it.
TEST_F(ServerTest, QueuedPlansRunInArrivalOrderAndHopelessDeadlinesAreRefusedAtOnce) {
  test::ServerProcess server(data(), {"--workers", "1", "--queue", "8"});
  Api api(server);
  const std::string id = upload_field(api);
  v1::PlanRequest slow = slow_request(id);
  slow.set_time_budget_s(0.3);  // each plan holds the worker 0.3 s
  v1::PlanResponse warm;
  ASSERT_TRUE(api.plan(slow, &warm).ok());  // the pool learns how long plans take
  std::vector<std::future<Clock::time_point>> done;
  for (int i = 0; i < 5; ++i) {
    done.push_back(std::async(std::launch::async, [&] {
      v1::PlanResponse r;
      EXPECT_TRUE(api.plan(slow, &r, 10).ok());
      return Clock::now();
    }));
    // Far apart enough that a loaded machine still sends them in this order.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // The queue is full of 0.3 s plans: a request with 0.2 s to go cannot start in time.
  const auto t0 = Clock::now();
  v1::PlanResponse r;
  const grpc::Status hopeless = api.plan(plan_request(id), &r, 0.2);
  const double refused_after = std::chrono::duration<double>(Clock::now() - t0).count();
  std::vector<Clock::time_point> ends;
  for (auto& f : done) ends.push_back(f.get());
  for (std::size_t i = 1; i < ends.size(); ++i) EXPECT_LT(ends[i - 1], ends[i]) << "plan " << i << " overtook";
  EXPECT_EQ(hopeless.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  EXPECT_NE(hopeless.error_message().find("not queued"), std::string::npos) << hopeless.error_message();
  EXPECT_LT(refused_after, 0.15);  // well before its own 0.2 s deadline
}

TEST_F(ServerTest, BearerTokenGuardsEveryRpcButHealth) {
  const std::string token_file = dir.file("token");
  std::ofstream(token_file) << "s3cret-token\n";
  test::ServerProcess server(data(), {"--auth-token-file", token_file});
  Api none(server), wrong(server, "nope"), right(server, "s3cret-token");
  for (const Api* api : {&none, &wrong}) {
    grpc::ClientContext ctx;
    api->prepare(ctx);
    v1::ListMapsResponse r;
    const grpc::Status st = api->stub->ListMaps(&ctx, {}, &r);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::UNAUTHENTICATED) << st.error_message();
    v1::MapInfo info;
    EXPECT_EQ(api->upload("x", "abc", v1::MAP_FORMAT_XYZ, &info).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  const std::string id = upload_field(right);
  v1::PlanResponse resp;
  ASSERT_TRUE(right.plan(plan_request(id), &resp).ok());
  EXPECT_EQ(none.plan(plan_request(id), &resp).error_code(), grpc::StatusCode::UNAUTHENTICATED);
  auto health = grpc::health::v1::Health::NewStub(server.channel());
  grpc::ClientContext hctx;
  grpc::health::v1::HealthCheckRequest hreq;
  grpc::health::v1::HealthCheckResponse hresp;
  ASSERT_TRUE(health->Check(&hctx, hreq, &hresp).ok());
  EXPECT_EQ(hresp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
}

TEST_F(ServerTest, HealthIsPerService) {
  test::ServerProcess server(data());
  auto health = grpc::health::v1::Health::NewStub(server.channel());
  for (const char* service : {"", "muons.v1.PlanningService"}) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest req;
    req.set_service(service);
    grpc::health::v1::HealthCheckResponse resp;
    ASSERT_TRUE(health->Check(&ctx, req, &resp).ok()) << service;
    EXPECT_EQ(resp.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  }
  grpc::ClientContext ctx;
  grpc::health::v1::HealthCheckRequest req;
  req.set_service("no.such.Service");
  grpc::health::v1::HealthCheckResponse resp;
  EXPECT_EQ(health->Check(&ctx, req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
}

TEST_F(ServerTest, StreamsProgressPerPhaseThenTheResult) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  grpc::ClientContext ctx;
  api.prepare(ctx);
  auto reader = api.stub->PlanStream(&ctx, plan_request(id));
  std::vector<std::string> events;
  v1::PlanEvent ev;
  bool result = false;
  while (reader->Read(&ev)) {
    if (ev.has_progress()) events.push_back(ev.progress().phase() + (ev.progress().done() ? " done" : " start"));
    if (ev.has_result()) {
      result = true;
      EXPECT_EQ(ev.result().outcome(), v1::PLAN_OUTCOME_SUCCESS);
    }
  }
  ASSERT_TRUE(reader->Finish().ok());
  EXPECT_TRUE(result);
  const std::vector<std::string> want = {"bi-rrt start", "bi-rrt done", "rrt* start", "rrt* done", "lto start", "lto done"};
  EXPECT_EQ(events, want);
}

// With a time budget the stream carries the path as it improves: one per phase, then each
// shorter path the refinement finds; the result is the last of them.
TEST_F(ServerTest, StreamsEachShorterPathWithinTheTimeBudget) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::PlanRequest req = plan_request(id, "PS3", 4);
  req.set_time_budget_s(0.4);
  auto reader = api.stub->PlanStream(&ctx, req);
  std::vector<v1::PathImprovement> seen;
  v1::PlanResponse result;
  v1::PlanEvent ev;
  while (reader->Read(&ev)) {
    if (ev.has_improvement()) seen.push_back(ev.improvement());
    if (ev.has_result()) result = ev.result();
  }
  ASSERT_TRUE(reader->Finish().ok());
  ASSERT_EQ(result.outcome(), v1::PLAN_OUTCOME_SUCCESS) << result.message();
  ASSERT_EQ(result.phases_size(), 4);
  EXPECT_EQ(result.phases(3).name(), "refine");
  EXPECT_LT(result.planning_time_ms(), 450);
  ASSERT_GE(seen.size(), 3u);
  EXPECT_EQ(seen[0].phase(), "bi-rrt");
  EXPECT_EQ(seen[2].phase(), "lto");
  for (std::size_t k = 3; k < seen.size(); ++k) EXPECT_LT(seen[k].path_length_m(), seen[k - 1].path_length_m());
  EXPECT_DOUBLE_EQ(seen.back().path_length_m(), result.path_length_m());
  EXPECT_EQ(seen.back().waypoints_size(), result.waypoints_size());
  EXPECT_NEAR(seen.back().waypoints(0).x(), -12, 1e-6);
}

TEST_F(ServerTest, AssessesTerrainAndListsPresets) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::AssessTerrainRequest req;
  req.set_map(id);
  auto* flat = req.add_poses();
  flat->set_x(-12);
  flat->set_y(5);
  auto* steep = req.add_poses();
  steep->set_x(3);
  steep->set_yaw(M_PI / 2);
  v1::AssessTerrainResponse resp;
  ASSERT_TRUE(api.stub->AssessTerrain(&ctx, req, &resp).ok());
  ASSERT_EQ(resp.assessments_size(), 2);
  EXPECT_TRUE(resp.assessments(0).traversable());
  EXPECT_EQ(resp.assessments(1).reason(), "roll");
  // The vehicle's rough-climb figures reach TA: allowed no climb steeper than 0.1 rad, the
  // hill's 17 deg flank at x = -7 is refused facing up it and passes facing down.
  grpc::ClientContext rctx;
  api.prepare(rctx);
  v1::AssessTerrainRequest climb;
  climb.set_map(id);
  climb.mutable_vehicle()->set_rough_climb_base(0.1);
  for (const double yaw : {0.0, M_PI}) {
    auto* p = climb.add_poses();
    p->set_x(-7);
    p->set_yaw(yaw);
  }
  v1::AssessTerrainResponse climbed;
  ASSERT_TRUE(api.stub->AssessTerrain(&rctx, climb, &climbed).ok());
  ASSERT_EQ(climbed.assessments_size(), 2);
  EXPECT_EQ(climbed.assessments(0).reason(), "rough_climb");
  EXPECT_TRUE(climbed.assessments(1).traversable()) << climbed.assessments(1).reason();
  grpc::ClientContext pctx;
  api.prepare(pctx);
  v1::ListParameterSetsResponse sets;
  ASSERT_TRUE(api.stub->ListParameterSets(&pctx, {}, &sets).ok());
  ASSERT_EQ(sets.sets_size(), 21);
  EXPECT_EQ(sets.sets(17).name(), "PS18");
  EXPECT_DOUBLE_EQ(sets.sets(17).values().n_max_avg(), 8.23);
}

// Every message of an AssessRegion call, read to the end.
struct RegionAnswer {
  grpc::Status status;
  v1::RegionGrid grid;
  std::vector<std::vector<v1::RegionCell>> layers;
  std::vector<std::string> verdicts;
  v1::RegionSummary summary;
  int messages = 0;
};

RegionAnswer assess_region(const Api& api, const v1::AssessRegionRequest& req) {
  grpc::ClientContext ctx;
  api.prepare(ctx);
  RegionAnswer a;
  auto reader = api.stub->AssessRegion(&ctx, req);
  v1::AssessRegionResponse m;
  while (reader->Read(&m)) {
    ++a.messages;
    if (m.has_grid()) {
      a.grid = m.grid();
      a.layers.resize(a.grid.layers());
    } else if (m.has_rows()) {
      auto& layer = a.layers.at(m.rows().layer());
      EXPECT_EQ(layer.size(), std::size_t{m.rows().first_row()} * a.grid.columns());  // rows arrive in order
      layer.insert(layer.end(), m.rows().cells().begin(), m.rows().cells().end());
      a.verdicts.assign(m.rows().verdicts().begin(), m.rows().verdicts().end());
    } else {
      a.summary = m.summary();
    }
  }
  a.status = reader->Finish();
  return a;
}

TEST_F(ServerTest, AssessRegionOverTheNetworkAgreesWithAssessTerrain) {
  // In UTM coordinates, so that the grid, the cells' levels and the poses are in the file's frame.
  const double ux = 431000.5, uy = 4512000.25;
  test::write_las(dir.file("utm.las"), field_points(), 1, {ux, uy, 1200.0});
  test::ServerProcess server(data());
  Api api(server);
  v1::MapHeader h;
  h.set_name("utm");
  h.set_format(v1::MAP_FORMAT_LAS);
  v1::MapInfo info;
  ASSERT_TRUE(api.upload(h, file_bytes(dir.file("utm.las")), &info).ok());
  v1::AssessRegionRequest req;
  req.set_map("utm");
  req.set_min_x(ux - 16), req.set_max_x(ux + 16), req.set_min_y(uy - 9), req.set_max_y(uy + 9);
  req.set_resolution(0.8);
  req.add_headings(0.0);
  req.add_headings(M_PI / 2);
  const RegionAnswer r = assess_region(api, req);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  ASSERT_EQ(r.grid.columns(), 40u);
  ASSERT_EQ(r.grid.rows(), 23u);  // 18 / 0.8 = 22.5: the last row reaches past min_y
  EXPECT_EQ(r.grid.map_id(), info.id());
  EXPECT_EQ(r.grid.vehicle_profile(), "husky");
  EXPECT_EQ(r.messages, 4);  // the grid, one message of rows per layer (920 cells), the summary
  ASSERT_EQ(r.layers.size(), 2u);
  // The same poses through AssessTerrain, in one request per layer.
  int passed = 0;
  for (int layer = 0; layer < 2; ++layer) {
    ASSERT_EQ(r.layers[layer].size(), 40u * 23u);
    v1::AssessTerrainRequest areq;
    areq.set_map("utm");
    for (uint32_t row = 0; row < r.grid.rows(); ++row)
      for (uint32_t col = 0; col < r.grid.columns(); ++col) {
        auto* p = areq.add_poses();
        p->set_x(r.grid.min_x() + (col + 0.5) * r.grid.resolution());
        p->set_y(r.grid.max_y() - (row + 0.5) * r.grid.resolution());
        p->set_yaw(r.grid.headings(layer));
      }
    grpc::ClientContext ctx;
    api.prepare(ctx);
    v1::AssessTerrainResponse aresp;
    ASSERT_TRUE(api.stub->AssessTerrain(&ctx, areq, &aresp).ok());
    for (int i = 0; i < aresp.assessments_size(); ++i) {
      const v1::TerrainAssessment& t = aresp.assessments(i);
      const v1::RegionCell& c = r.layers[layer][i];
      ASSERT_EQ(r.verdicts.at(c.verdict()), t.reason()) << "cell " << i << " layer " << layer;
      EXPECT_FLOAT_EQ(c.roll(), static_cast<float>(t.pose().roll()));
      EXPECT_FLOAT_EQ(c.pitch(), static_cast<float>(t.pose().pitch()));
      EXPECT_EQ(static_cast<int>(c.points()), t.points());
      if (c.has_level()) {
        EXPECT_NEAR(c.level(), t.pose().z(), 1e-3);  // float: ~0.1 mm at 1,200 m
      }
      passed += t.traversable();
    }
  }
  EXPECT_GT(passed, 0);
  EXPECT_LT(passed, 2 * 40 * 23);  // the hill's flanks fail, the field passes
  int64_t counted = 0;
  for (const auto& c : r.summary.cells()) counted += c.count();
  EXPECT_EQ(counted, 2 * 40 * 23);
  EXPECT_GT(r.summary.ta_evaluations(), 0u);

  // No box, no headings: the whole map at 0.5 m, worst over 8 headings.
  v1::AssessRegionRequest whole;
  whole.set_map(info.id());
  const RegionAnswer w = assess_region(api, whole);
  ASSERT_TRUE(w.status.ok()) << w.status.error_message();
  EXPECT_TRUE(w.grid.worst());
  EXPECT_EQ(w.grid.headings_size(), 8);
  EXPECT_EQ(w.grid.layers(), 1u);
  EXPECT_NEAR(w.grid.min_x(), info.bounds().min_x(), 1e-6);
  EXPECT_NEAR(w.grid.max_y(), info.bounds().max_y(), 1e-6);
  EXPECT_EQ(w.grid.columns(), static_cast<uint32_t>(std::ceil((info.bounds().max_x() - info.bounds().min_x()) / 0.5)));
  EXPECT_EQ(w.layers[0].size(), std::size_t{w.grid.columns()} * w.grid.rows());
  // A fine grid comes in many messages of whole rows, in order (checked as they are read).
  whole.set_resolution(0.1);
  whole.set_worst_over_headings(1);
  const RegionAnswer fine = assess_region(api, whole);
  ASSERT_TRUE(fine.status.ok()) << fine.status.error_message();
  EXPECT_EQ(fine.layers[0].size(), std::size_t{fine.grid.columns()} * fine.grid.rows());
  EXPECT_GE(fine.messages, 2 + static_cast<int>(fine.layers[0].size() / 8192));

  // Bad requests name the field; an unknown map is NOT_FOUND.
  const auto error = [&](const v1::AssessRegionRequest& bad) {
    const RegionAnswer a = assess_region(api, bad);
    EXPECT_EQ(a.messages, 0);
    return std::to_string(a.status.error_code()) + " " + a.status.error_message();
  };
  v1::AssessRegionRequest bad = req;
  bad.set_worst_over_headings(4);
  EXPECT_EQ(error(bad).rfind("3 worst_over_headings:", 0), 0u) << error(bad);
  bad = req;
  bad.set_resolution(0.001);
  EXPECT_EQ(error(bad).rfind("3 resolution:", 0), 0u) << error(bad);
  bad = req;
  bad.set_max_x(ux - 20);
  EXPECT_EQ(error(bad).rfind("3 max_x:", 0), 0u) << error(bad);
  bad = req;
  bad.set_vehicle_profile("tank");
  EXPECT_EQ(error(bad).rfind("3 vehicle_profile:", 0), 0u) << error(bad);
  bad = req;
  bad.set_map("nowhere");
  EXPECT_EQ(error(bad).rfind("5 ", 0), 0u) << error(bad);
}

TEST_F(ServerTest, AGeoTiffDemUploadsAndPlansInItsOwnCoordinates) {
  const test::Dem d;  // 30 x 20 m of UTM 15N at 0.5 m, a 2 m nodata hole in the middle
  test::write_dem(dir.file("dem.tif"), d);
  test::ServerProcess server(data());
  Api api(server);
  v1::MapInfo info;
  ASSERT_TRUE(api.upload("dem", file_bytes(dir.file("dem.tif")), v1::MAP_FORMAT_GEOTIFF, &info).ok());
  EXPECT_EQ(info.format(), v1::MAP_FORMAT_GEOTIFF);
  EXPECT_NEAR(info.bounds().min_x(), d.x0 + 0.25, 0.01);  // cell centres, within 1 cm
  EXPECT_NEAR(info.bounds().max_y(), d.y0 - 0.25, 0.01);
  EXPECT_NEAR(info.bounds().max_x(), d.x0 + 29.75, 0.01);
  EXPECT_NEAR(info.spacing_m(), 0.5, 0.01);
  EXPECT_EQ(info.crs().rfind("EPSG:26915", 0), 0u) << info.crs();
  EXPECT_EQ(info.units(), "metre, from the file's CRS");
  EXPECT_DOUBLE_EQ(info.xy_unit_m(), 1.0);
  const double hx = d.x0 + 15.25, hy = d.y0 - 10.25;  // the hole's centre
  v1::PlanRequest req;
  req.set_map("dem");
  req.mutable_start()->set_x(d.x0 + 3);
  req.mutable_start()->set_y(hy);
  req.mutable_goal()->set_x(d.x0 + 27);
  req.mutable_goal()->set_y(hy);
  req.set_preset("PS3");
  req.set_seed(3);
  v1::PlanResponse resp;
  const grpc::Status st = api.plan(req, &resp);
  ASSERT_TRUE(st.ok()) << st.error_message();
  ASSERT_EQ(resp.outcome(), v1::PLAN_OUTCOME_SUCCESS) << resp.message();
  EXPECT_NEAR(resp.waypoints(0).x(), d.x0 + 3, 1e-6);
  for (const auto& w : resp.waypoints()) {
    const double i = (w.x() - d.x0) / d.cell - 0.5, j = (d.y0 - w.y()) / d.cell - 0.5;
    EXPECT_NEAR(w.z(), d.height(0, 0) + 0.05 * i - 0.02 * j, 0.02);  // on the DEM's plane
    const int ci = static_cast<int>(std::floor((w.x() - d.x0) / d.cell)), cj = static_cast<int>(std::floor((d.y0 - w.y()) / d.cell));
    EXPECT_FALSE(d.hole(ci, cj)) << "waypoint (" << w.x() << ", " << w.y() << ") over a nodata cell";  // around the hole
  }
  // TA sees the hole where the raster has nodata.
  v1::AssessRegionRequest region;
  region.set_map("dem");
  region.set_resolution(1.0);
  const RegionAnswer r = assess_region(api, region);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(r.grid.crs(), info.crs());
  const int col = static_cast<int>((hx - r.grid.min_x()) / 1.0), row = static_cast<int>((r.grid.max_y() - hy) / 1.0);
  EXPECT_EQ(r.verdicts.at(r.layers[0][row * r.grid.columns() + col].verdict()), "hole");
  EXPECT_EQ(r.verdicts.at(r.layers[0][row * r.grid.columns() + 3].verdict()), "traversable");
}

TEST_F(ServerTest, ManyClientsAtOnceDoNotCorruptAnything) {
  test::ServerProcess server(data(), {"--workers", "2", "--queue", "64"});
  Api api(server);
  const std::string id = upload_field(api);
  std::atomic<int> ok{0}, failed{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < 8; ++c)
    clients.emplace_back([&, c] {
      Api mine(server);
      for (int i = 0; i < 4; ++i) {
        v1::PlanResponse r;
        const grpc::Status st = mine.plan(plan_request(id, "PS3", c * 10 + i), &r);
        (st.ok() && r.outcome() == v1::PLAN_OUTCOME_SUCCESS ? ok : failed)++;
        if (c % 4 == 0) {  // some clients also upload and delete their own maps meanwhile
          v1::MapInfo info;
          PointList small(field_points().begin(), field_points().begin() + 20000);
          test::TempDir mine_dir;
          if (mine.upload("tmp", encoded(small, CloudFormat::RawXyz, mine_dir), v1::MAP_FORMAT_XYZ, &info).ok()) {
            grpc::ClientContext ctx;
            mine.prepare(ctx);
            v1::DeleteMapRequest d;
            d.set_map(info.id());
            v1::DeleteMapResponse out;
            mine.stub->DeleteMap(&ctx, d, &out);
          }
        }
      }
    });
  for (auto& t : clients) t.join();
  EXPECT_EQ(ok.load(), 32);
  EXPECT_EQ(failed.load(), 0);
  const auto maps = api.maps();
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_EQ(maps[0].id(), id);
}

TEST_F(ServerTest, ServesPrometheusMetrics) {
  test::ServerProcess server(data());
  Api api(server);
  const std::string id = upload_field(api);
  v1::PlanResponse resp;
  ASSERT_TRUE(api.plan(plan_request(id), &resp).ok());
  const std::string body = metrics_text(server.metrics_port());
  EXPECT_NE(body.find("muons_requests_total{code=\"OK\",method=\"Plan\"} 1"), std::string::npos) << body;
  EXPECT_NE(body.find("muons_plans_total{outcome=\"success\"} 1"), std::string::npos);
  EXPECT_NE(body.find("muons_plan_duration_seconds_count 1"), std::string::npos);
  // One plan, which waited for nothing: its queue wait is counted and small.
  EXPECT_NE(body.find("muons_plan_queue_wait_seconds_count 1"), std::string::npos) << body;
  const auto sum_at = body.find("muons_plan_queue_wait_seconds_sum ");
  ASSERT_NE(sum_at, std::string::npos);
  EXPECT_LT(std::stod(body.substr(sum_at + std::strlen("muons_plan_queue_wait_seconds_sum "))), 1.0);
  EXPECT_NE(body.find("muons_maps{state=\"stored\"} 1"), std::string::npos);
  EXPECT_NE(body.find("muons_build_info{version=\"" + std::string(kVersion) + "\"} 1"), std::string::npos);

  // The saved tiles beside the map file are counted as the files on disk hold them, and go
  // with the map.
  const auto gauge = [&](const std::string& name) { return metric_value(server.metrics_port(), name); };
  uint64_t on_disk = 0;
  for (const auto& f : std::filesystem::directory_iterator(data() + "/maps/" + id + ".tiles")) on_disk += f.file_size();
  EXPECT_GT(on_disk, 0u);
  EXPECT_EQ(gauge("muons_map_tile_bytes_stored"), static_cast<double>(on_disk));
  grpc::ClientContext ctx;
  api.prepare(ctx);
  v1::DeleteMapRequest d;
  d.set_map(id);
  v1::DeleteMapResponse out;
  ASSERT_TRUE(api.stub->DeleteMap(&ctx, d, &out).ok());
  EXPECT_EQ(gauge("muons_map_tile_bytes_stored"), 0.0);
  EXPECT_EQ(gauge("muons_map_bytes_stored"), 0.0);
}

}  // namespace
}  // namespace muons
