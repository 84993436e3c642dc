#pragma once
// What the service tests share: a test map, a client of the API, the usual plan request.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "../planner/test_maps.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/v1/planning.grpc.pb.h"
#include "chunked_stream.hpp"
#include "server_process.hpp"

namespace muons {

// A 30 x 20 m field with a steep 6 m hill in the middle (60 k points).
inline const PointList& field_points() {
  static const PointList pts = synthetic::sample_heightfield(-15, -10, 15, 10, 0.1, [](double x, double y) {
    return 6.0 * std::exp(-(x * x + y * y) / 18.0);
  });
  return pts;
}

inline std::string file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::string encoded(const PointList& pts, CloudFormat format, const test::TempDir& dir) {
  const std::string path = dir.file(std::string("map.") + cloud_format_name(format));
  save_point_cloud(path, pts, format);
  return file_bytes(path);
}

struct Api {
  std::unique_ptr<v1::PlanningService::Stub> stub;
  std::string token;
  explicit Api(const test::ServerProcess& s, std::string t = "") : stub(v1::PlanningService::NewStub(s.channel())), token(std::move(t)) {}
  void prepare(grpc::ClientContext& ctx, double timeout_s = 60) const {
    if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1000)));
  }
  grpc::Status upload(const std::string& name, const std::string& bytes, v1::MapFormat format, v1::MapInfo* info,
                      bool drop_non_finite = false, std::size_t chunk = 256 << 10) const {
    v1::MapHeader h;
    h.set_name(name);
    h.set_format(format);
    h.set_drop_non_finite(drop_non_finite);
    return upload(h, bytes, info, chunk);
  }
  grpc::Status upload(const v1::MapHeader& header, const std::string& bytes, v1::MapInfo* info,
                      std::size_t chunk = 256 << 10) const {
    grpc::ClientContext ctx;
    prepare(ctx);
    auto w = stub->UploadMap(&ctx, info);
    v1::UploadMapRequest h;
    *h.mutable_header() = header;
    return test::write_chunked(*w, h, bytes, chunk);
  }
  grpc::Status plan(const v1::PlanRequest& req, v1::PlanResponse* resp, double timeout_s = 60) const {
    grpc::ClientContext ctx;
    prepare(ctx, timeout_s);
    return stub->Plan(&ctx, req, resp);
  }
  std::vector<v1::MapInfo> maps() const {
    grpc::ClientContext ctx;
    prepare(ctx);
    v1::ListMapsResponse r;
    EXPECT_TRUE(stub->ListMaps(&ctx, {}, &r).ok());
    return {r.maps().begin(), r.maps().end()};
  }
};

// The server's Prometheus page, by a plain HTTP GET over loopback.
inline std::string metrics_text(int port) {
  const std::string cmd = "exec 3<>/dev/tcp/127.0.0.1/" + std::to_string(port) +
                          "; printf 'GET /metrics HTTP/1.0\\r\\n\\r\\n' >&3; cat <&3";
  FILE* p = popen(("bash -c \"" + cmd + "\"").c_str(), "r");
  if (!p) return {};
  std::string body;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) body.append(buf, n);
  pclose(p);
  return body;
}

// One unlabelled metric's value on that page; -1 when it is not there.
inline double metric_value(int port, const std::string& name) {
  const std::string text = metrics_text(port);
  const std::size_t at = text.find("\n" + name + " ");
  return at == std::string::npos ? -1.0 : std::stod(text.substr(at + name.size() + 2));
}

// On the paper's vehicle and planner (husky-paper): these tests are about the planner's and the
// service's own behaviour; the default profile has its own test.

inline v1::PlanRequest plan_request(const std::string& map, const std::string& preset = "PS3", uint64_t seed = 1) {
  v1::PlanRequest r;
  r.set_map(map);
  r.set_vehicle_profile("husky-paper");
  r.mutable_start()->set_x(-12);
  r.mutable_start()->set_y(0);
  r.mutable_goal()->set_x(12);
  r.mutable_goal()->set_y(0);
  r.set_preset(preset);
  r.set_seed(seed);
  return r;
}


// A plan that runs for seconds: RRT* with r_near over the whole map and an exit threshold
// it never reaches.
inline v1::PlanRequest slow_request(const std::string& map) {
  v1::PlanRequest r = plan_request(map);
  auto* v = r.mutable_values();
  v->set_r_exp_birrt(1.0);
  v->set_k(1.0);
  v->set_r_exp_rrtstar(1.0);
  v->set_alpha(0.01);
  v->set_n_max_avg(1e9);
  v->set_delta_max(0.5);
  v->set_delta_min(0.01);
  return r;
}

}  // namespace muons
