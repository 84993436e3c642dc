// muons-client: a command-line client for every RPC of the muons planning service.
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <climits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_args.hpp"
#include "client.hpp"
#include "grpc/health/v1/health.grpc.pb.h"
#include "muons/error.hpp"
#include "muons/geo_export.hpp"
#include "muons/plan_json.hpp"
#include "muons/vehicle_profile.hpp"
#include "muons/v1/planning.grpc.pb.h"

namespace {

using muons::InputError;
using namespace muons::client;

const char* kUsage = R"(usage: muons-client [options] COMMAND [arguments]
Talks to a muons-server.
commands:
  upload FILE [--name NAME] [--format pcd|ply|xyz|las|tif] [--frame FRAME] [--drop-non-finite]
       [--ground-only]                 LAS: keep only ground points (class 2)
       [--units m|ft|us-ft]            the coordinates' unit when the file declares none or the
                                       wrong one (default: the file's; none: metres)
       [--keep-outliers]               keep stray returns (removed and counted by default)
  maps                            list the stored maps
  get MAP                         one map's record (MAP: id or unique name; MAP@N: its version N)
  delete MAP [--versions-before N]   the map, or only its versions before N
  update MAP                      change the map as one new version (plans already running keep theirs):
       [--add SCAN [--format F] [--units U] [--drop-non-finite]]   add a scan in the map's frame
       [--origin X,Y,Z]                the scan's sensor origin: clear old points its beams passed through
       [--remove-box X0,Y0,X1,Y1[,Z0,Z1]] ...       remove the points in a box (optionally a z range)
       [--remove-polygon X1,Y1,X2,Y2,X3,Y3...] ...  remove the points in a polygon
       [--expect-version N]            refuse (ABORTED) unless the map is at version N
  plan MAP[@N] --start X,Y[,YAW] --goal X,Y[,YAW] [--start-z Z] [--goal-z Z]
       [--params PS3 | --param-values r_bi,k,r_rrt,alpha,n_max,d_max,d_min]
       [--seed N] [--time-budget S] [--paper-mode] [--stream] [--out FILE]
       [--goal-tolerance M] [--allow-untraversable-start] [--partial-extensions]
       [--birrt-iterations N]          Bi-RRT's iteration cap (default: the profile's)
       [--birrt-focus N]               after the cap, N more iterations where the trees came nearest (0: none)
       [--no-capability-search]        no second search at the profile's capability after NO_PATH (husky: on)
       [--keep-out X,Y,R] ...          no pose of the path reaches into this disc (m; repeatable)
       [--birrt-fixed-cap]             keep that cap on maps larger than 100 m x 100 m (husky: it grows)
       [--refine-time S]               after the three phases, refine for at most S s
       [--refine-evaluations N]        ... or for at most N TA evaluations (the same path anywhere)
       [--w-turn W]                    the refinement's turn cost (m per rad of heading change)
       [--w-terrain W]                 the refinement's terrain cost (a metre costs 1 + W x its TA cost)
       [--good-enough M]               with --stream: stop at the first path no longer than M m
       [--geojson FILE]                the path as GeoJSON (the map's coordinates and CRS)
  assess MAP --pose X,Y[,YAW] [--pose ...]   terrain assessment at poses
  assess-map MAP [--box X0,Y0,X1,Y1] [--res M]   TA over a grid (default: the whole map, 0.5 m)
       [--headings N | --heading DEG ...]  worst over N headings (default 8), or one layer each
       [--z-from Z]                    pick a level of a multi-level map
       [--png FILE [--plan PLAN.json] [--layer I]]   a picture: verdicts, legend, scale, north,
                                       and the path of a plan written by plan --out
       [--geotiff FILE]                the raster for GIS tools (6 bands per layer, the map's CRS)
       plan, assess and assess-map take --vehicle NAME|FILE (a profile the server knows,
       default husky, or a profile file) and per-field overrides (below)
  profiles                        the vehicle profiles the server knows
  put-profile FILE                store a profile file's profiles on the server
  delete-profile NAME
  presets                         the parameter sets
  health [SERVICE]                the standard gRPC health check
options:
  --server ADDR        default 127.0.0.1:50051 (or MUONS_SERVER)
  --token TOKEN | --token-file FILE   bearer token (or MUONS_TOKEN)
  --tls [--tls-ca FILE] [--tls-server-name NAME]   use TLS (default roots unless --tls-ca)
  --timeout S          RPC deadline in seconds (default 600, at most 604800; plans also take --time-budget)
  --json               print the response as JSON instead of a summary
exit status: 0 ok, 1 the plan's outcome is not success (or health is not SERVING),
             2 bad usage, 64 + the gRPC status code on an RPC error (as grpcurl does)
)";

void print_profile(const v1::VehicleProfile& p) {
  const auto& v = p.vehicle();
  const auto& pl = p.planner();
  std::printf("%-16s %s%s\n", p.name().c_str(), p.description().c_str(), p.builtin() ? "  (built in)" : "");
  std::printf("    %.2f x %.2f m  roll %.3f  pitch [%.3f, %.3f]  roughness %.3f m  clearance %.3f m  tracking %.2f m\n",
              v.length(), v.width(), v.roll_limit(), v.pitch_min(), v.pitch_max(), v.roughness_limit(),
              v.ground_clearance(), v.tracking_margin());
  std::printf("    partial extensions %s  Bi-RRT cap %d%s  focus %d  refinement %lld TA evaluations  turn cost %.2f  terrain cost %.2f"
              "  start forgiven %s  goal tolerance %.2f m\n",
              pl.partial_extensions() ? "on" : "off", pl.birrt_max_iterations(),
              pl.birrt_scale_with_map() ? " (grows with the map)" : "", pl.birrt_focus_iterations(),
              static_cast<long long>(pl.refine_evaluations()), pl.w_turn(), pl.w_terrain(),
              pl.allow_untraversable_start() ? "on" : "off", pl.goal_tolerance_m());
  if (p.has_capability()) {
    const auto& c = p.capability();
    std::printf("    capability (no path within the limits: searched again at) roll %.3f  pitch [%.3f, %.3f]  roughness %.3f m  "
                "clearance %.3f m\n",
                c.roll_limit(), c.pitch_min(), c.pitch_max(), c.roughness_limit(), c.ground_clearance());
  }
}

void print_map(const v1::MapInfo& m) {
  const auto& b = m.bounds();
  std::printf("%s  %-24s %10llu points  spacing %.3f m  %.1f x %.1f m  %.1f MB  %s%s\n", m.id().c_str(), m.name().c_str(),
              static_cast<unsigned long long>(m.point_count()), m.spacing_m(), b.max_x() - b.min_x(),
              b.max_y() - b.min_y(), m.byte_size() / 1e6, v1::MapFormat_Name(m.format()).c_str() + 11,
              m.loaded() ? "  loaded" : "");
  std::printf("    units %s%s%s\n", m.units().c_str(), m.crs().empty() ? "" : ", CRS ", m.crs().c_str());
  if (m.version() > 1 || m.oldest_version() > 1)
    std::printf("    version %llu (versions kept %llu to %llu)\n", static_cast<unsigned long long>(m.version()),
                static_cast<unsigned long long>(m.oldest_version()), static_cast<unsigned long long>(m.version()));
}

int cmd_upload(Client& c, const muons::cli::Args& a, const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw InputError(path, "cannot open file");
  const std::size_t total = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  const v1::MapFormat format = file_format(path, a.get("format"), "--format");
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::MapInfo info;
  auto writer = c.stub->UploadMap(&ctx, &info);
  v1::UploadMapRequest req;
  auto* h = req.mutable_header();
  const std::string base = path.substr(path.find_last_of('/') + 1);
  h->set_name(a.get("name").value_or(base.substr(0, base.find_last_of('.'))));
  h->set_format(format);
  h->set_frame(a.get("frame").value_or(""));
  h->set_drop_non_finite(a.flag("drop-non-finite"));
  h->set_ground_only(a.flag("ground-only"));
  h->set_keep_outliers(a.flag("keep-outliers"));
  h->set_units(a.get("units").value_or(""));
  bool ok = writer->Write(req);
  std::string buf(1 << 20, '\0');
  std::size_t sent = 0;
  SendProgress progress("uploading " + base, total);
  while (ok && sent < total) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::size_t n = static_cast<std::size_t>(in.gcount());
    if (n == 0) break;
    v1::UploadMapRequest chunk;
    chunk.set_chunk(buf.data(), n);
    ok = writer->Write(chunk);
    sent += n;
    progress.sent(sent);
  }
  progress.done();
  writer->WritesDone();
  const grpc::Status st = writer->Finish();
  if (!st.ok()) return rpc_failed(st);
  if (c.json) std::cout << to_json(info);
  else {
    std::printf("stored ");
    print_map(info);
    std::printf("ingest %.0f ms%s%s%s\n", info.ingest_ms(),
                info.outliers_removed() ? (", " + std::to_string(info.outliers_removed()) + " stray returns removed").c_str() : "",
                info.non_finite_removed() ? (", " + std::to_string(info.non_finite_removed()) + " non-finite points removed").c_str() : "",
                info.not_ground_removed() ? (", " + std::to_string(info.not_ground_removed()) + " points not classified ground left out").c_str() : "");
  }
  return 0;
}

v1::Endpoint endpoint(const muons::cli::Args& a, const std::string& name) {
  auto opt = a.get(name);
  if (!opt) throw InputError("--" + name, "is required");
  const auto v = muons::cli::parse_list("--" + name, *opt, 2, 3);
  v1::Endpoint e;
  e.set_x(v[0]);
  e.set_y(v[1]);
  if (v.size() > 2) e.set_yaw(v[2]);
  if (auto z = a.get(name + "-z")) e.set_z(muons::cli::parse_double("--" + name + "-z", *z));
  return e;
}

void print_plan(const v1::PlanResponse& r) {
  std::printf("outcome     %s%s%s\n", v1::PlanOutcome_Name(r.outcome()).c_str() + 13, r.message().empty() ? "" : ": ",
              r.message().c_str());
  if (r.has_goal_substitute())  // the goal failed TA, or passed and no edge entered it
    std::printf("goal        substituted (goal %s): (%.2f, %.2f, %.2f)\n",
                r.goal_assessment().traversable() ? "passes, no edge enters it"
                                                  : ("was " + r.goal_assessment().reason()).c_str(),
                r.goal_substitute().x(), r.goal_substitute().y(), r.goal_substitute().z());
  if (r.start_forgiven()) std::printf("start       %s, allowed\n", r.start_assessment().reason().c_str());
  if (r.at_capability())
    std::printf("vehicle     at its capability (no path within its limits): roughness %.3f m, pitch [%.3f, %.3f], roll %.3f\n",
                r.vehicle().roughness_limit(), r.vehicle().pitch_min(), r.vehicle().pitch_max(), r.vehicle().roll_limit());
  if (r.has_nearest_passing())
    std::printf("passes at   (%.2f, %.2f, %.2f): the nearest pose on the endpoint's level that passes TA\n",
                r.nearest_passing().x(), r.nearest_passing().y(), r.nearest_passing().z());
  if (r.has_frontier()) {  // one line: where the search stopped and what blocked it
    const auto& f = r.frontier();
    std::printf("frontier    start tree %.2f m from the goal at (%.2f, %.2f), trees %.2f m apart at (%.2f, %.2f), blocked by",
                f.distance_to_goal_m(), f.nearest_to_goal().x(), f.nearest_to_goal().y(), f.gap_m(),
                0.5 * (f.gap_start().x() + f.gap_goal().x()), 0.5 * (f.gap_start().y() + f.gap_goal().y()));
    for (int i = 0; i < f.blocked_by_size() && i < 4; ++i)
      std::printf("%s %s %lld", i ? "," : "", f.blocked_by(i).reason().c_str(), static_cast<long long>(f.blocked_by(i).count()));
    std::printf("%s\n", f.blocked_by_size() ? "" : " nothing");
  }
  if (r.waypoints_size() > 0) {
    const auto &s = r.waypoints(0), &g = r.waypoints(r.waypoints_size() - 1);
    const double straight = std::hypot(g.x() - s.x(), g.y() - s.y());
    std::printf("path        %.2f m over %d waypoints (straight line %.2f m, excess %.2f m)\n", r.path_length_m(),
                r.waypoints_size(), straight, r.path_length_m() - straight);
  }
  if (r.has_path_terrain()) {
    const auto& t = r.path_terrain();
    const auto& h = t.hardest();
    std::printf("terrain     TA cost mean %.2f, max %.2f at (%.2f, %.2f): roll %.3f, pitch %.3f rad, roughness %.3f m",
                t.mean_ta_cost(), t.max_ta_cost(), h.pose().x(), h.pose().y(), h.pose().roll(), h.pose().pitch(),
                h.roughness());
    if (t.failing_edges() > 0) {
      std::printf(", %d edges fail TA between waypoints (", t.failing_edges());
      for (int i = 0; i < t.failing_by_size(); ++i)
        std::printf("%s%s %lld", i ? ", " : "", t.failing_by(i).reason().c_str(), static_cast<long long>(t.failing_by(i).count()));
      if (t.failing_beside() > 0) std::printf("; %d beside", t.failing_beside());
      std::printf(")");
    }
    std::printf("\n");
  }
  if (r.has_vehicle()) {  // the limits the path keeps (the profile's, with the request's overrides)
    const auto& v = r.vehicle();
    std::printf("vehicle     %.2f x %.2f m, roll %.3f, pitch %.3f..%.3f rad, roughness %.3f m\n", v.length(), v.width(),
                v.roll_limit(), v.pitch_min(), v.pitch_max(), v.roughness_limit());
  }
  std::printf("planning    %.1f ms on the server, %llu TA evaluations\n", r.planning_time_ms(),
              static_cast<unsigned long long>(r.ta_evaluations()));
  for (const auto& p : r.phases())
    std::printf("  %-7s %8.1f ms %6d iterations %6d vertices %8.2f m  exit: %s\n", p.name().c_str(), p.time_ms(),
                p.iterations(), p.vertices(), p.path_length_m(), p.exit().c_str());
}

// The plan's path as GeoJSON, in the map file's coordinates and with its CRS (GetMap).
void write_plan_geojson(Client& c, const std::string& file, const v1::PlanRequest& req, const v1::PlanResponse& resp) {
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::GetMapRequest get;
  get.set_map(req.map());
  v1::MapInfo info;
  const grpc::Status st = c.stub->GetMap(&ctx, get, &info);
  if (!st.ok()) throw InputError("--geojson", "cannot read the map's CRS: " + st.error_message());
  std::vector<Eigen::Vector3d> path;
  for (const auto& w : resp.waypoints()) path.emplace_back(w.x(), w.y(), w.z());
  char length[32];
  std::snprintf(length, sizeof length, "%.3f", resp.path_length_m());
  const std::string json = muons::path_geojson(
      path, info.crs(),
      {{"map", "\"" + muons::json_escape(info.id()) + "\""},
       {"outcome", "\"" + std::string(v1::PlanOutcome_Name(resp.outcome()).c_str() + 13) + "\""},
       {"path_length_m", length},
       {"crs", "\"" + muons::json_escape(info.crs()) + "\""}},
      info.xy_unit_m() > 0 ? info.xy_unit_m() : 1.0, info.z_unit_m() > 0 ? info.z_unit_m() : 1.0);
  std::ofstream f(file);
  f << json;
  if (!f) throw InputError("--geojson", "cannot write " + file);
}

int cmd_plan(Client& c, const muons::cli::Args& a, const std::string& map) {
  v1::PlanRequest req;
  req.set_map(map);
  *req.mutable_start() = endpoint(a, "start");
  *req.mutable_goal() = endpoint(a, "goal");
  if (auto v = a.get("param-values")) {
    if (a.get("params")) throw InputError("--param-values", "give either --params or --param-values, not both");
    const auto p = muons::cli::parse_list("--param-values", *v, 7, 7);
    auto* pv = req.mutable_values();
    pv->set_r_exp_birrt(p[0]);
    pv->set_k(p[1]);
    pv->set_r_exp_rrtstar(p[2]);
    pv->set_alpha(p[3]);
    pv->set_n_max_avg(p[4]);
    pv->set_delta_max(p[5]);
    pv->set_delta_min(p[6]);
  } else {
    req.set_preset(a.get("params").value_or(muons::kDefaultParameterSet));
  }
  if (const auto file = choose_vehicle(a, req)) {  // a file's planner settings, all of them
    const v1::ProfilePlanner& pl = file->planner();
    req.set_partial_extensions(pl.partial_extensions());
    req.set_birrt_max_iterations(pl.birrt_max_iterations());
    req.set_birrt_scale_with_map(pl.birrt_scale_with_map());
    req.set_birrt_focus_iterations(pl.birrt_focus_iterations());
    req.set_refine_evaluations(pl.refine_evaluations());
    req.set_w_turn(pl.w_turn());
    req.set_w_terrain(pl.w_terrain());
    req.set_allow_untraversable_start(pl.allow_untraversable_start());
    req.set_goal_tolerance_m(pl.goal_tolerance_m());
    if (file->has_capability()) *req.mutable_capability() = file->capability();
  }
  if (a.flag("no-capability-search")) req.set_search_at_capability(false);
  for (const std::string& z : a.all("keep-out")) {  // the server checks the zones and names them
    const auto v = muons::cli::parse_list("--keep-out", z, 3, 3);
    v1::KeepOutZone* zone = req.add_keep_out();
    zone->set_x(v[0]);
    zone->set_y(v[1]);
    zone->set_radius(v[2]);
  }
  if (auto v = a.get("seed")) req.set_seed(muons::cli::parse_seed("--seed", *v));
  if (auto v = a.get("time-budget")) req.set_time_budget_s(muons::cli::parse_double("--time-budget", *v));
  req.set_paper_mode(a.flag("paper-mode"));
  if (auto v = a.get("goal-tolerance")) req.set_goal_tolerance_m(muons::cli::parse_double("--goal-tolerance", *v));
  if (a.flag("allow-untraversable-start")) req.set_allow_untraversable_start(true);
  if (a.flag("partial-extensions")) req.set_partial_extensions(true);
  if (a.flag("birrt-fixed-cap")) req.set_birrt_scale_with_map(false);
  if (auto v = a.get("refine-time")) req.set_refine_time_s(muons::cli::parse_double("--refine-time", *v));
  if (auto v = a.get("refine-evaluations"))  // the server checks the range and names the field
    req.set_refine_evaluations(muons::cli::parse_int("--refine-evaluations", *v));
  if (auto v = a.get("w-turn")) req.set_w_turn(muons::cli::parse_double("--w-turn", *v));
  if (auto v = a.get("w-terrain")) req.set_w_terrain(muons::cli::parse_double("--w-terrain", *v));
  if (auto v = a.get("birrt-iterations"))  // the server checks the range and names the field
    req.set_birrt_max_iterations(static_cast<int32_t>(muons::cli::parse_int("--birrt-iterations", *v, 1, INT32_MAX)));
  if (auto v = a.get("birrt-focus"))  // the server checks the range and names the field
    req.set_birrt_focus_iterations(static_cast<int32_t>(muons::cli::parse_int("--birrt-focus", *v, 0, INT32_MAX)));
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::PlanResponse resp;
  grpc::Status st;
  std::optional<double> good_enough;
  if (auto v = a.get("good-enough")) {
    good_enough = muons::cli::parse_positive("--good-enough", *v, "m");
    if (!a.flag("stream")) throw InputError("--good-enough", "needs --stream (it watches the path improve)");
  }
  if (a.flag("stream")) {
    auto reader = c.stub->PlanStream(&ctx, req);
    v1::PlanEvent ev;
    bool stopped_early = false;
    while (reader->Read(&ev)) {
      if (ev.has_improvement()) {
        const auto& i = ev.improvement();
        if (c.json) std::cout << to_json(ev);
        else std::fprintf(stderr, "path    %.2f m at %.1f ms (%s)\n", i.path_length_m(), i.time_ms(), i.phase().c_str());
        if (good_enough && i.path_length_m() <= *good_enough && !stopped_early) {
          // Good enough: keep this path and end the call (the server stops planning).
          stopped_early = true;
          resp.set_outcome(v1::PLAN_OUTCOME_SUCCESS);
          char msg[96];
          std::snprintf(msg, sizeof msg, "stopped by the client at a path of %.2f m (--good-enough)", i.path_length_m());
          resp.set_message(msg);
          *resp.mutable_waypoints() = i.waypoints();
          resp.set_path_length_m(i.path_length_m());
          resp.set_planning_time_ms(i.time_ms());
          ctx.TryCancel();
        }
      } else if (ev.has_progress()) {
        const auto& p = ev.progress();
        if (c.json) std::cout << to_json(ev);
        else if (p.done())
          std::fprintf(stderr, "%-7s done in %.1f ms (%s)\n", p.phase().c_str(), p.stats().time_ms(), p.stats().exit().c_str());
        else
          std::fprintf(stderr, "%-7s started\n", p.phase().c_str());
      } else if (ev.has_result() && !stopped_early) {
        resp = ev.result();
      }
    }
    st = reader->Finish();
    if (stopped_early) st = grpc::Status::OK;
  } else {
    st = c.stub->Plan(&ctx, req, &resp);
  }
  if (!st.ok()) return rpc_failed(st);
  if (auto out = a.get("out")) {
    std::ofstream f(*out);
    f << to_json(resp);
    if (!f) throw InputError("--out", "cannot write " + *out);
  }
  if (auto out = a.get("geojson")) {
    if (resp.waypoints_size() > 0) write_plan_geojson(c, *out, req, resp);
    else std::fprintf(stderr, "muons-client: the plan has no path: %s not written (--geojson)\n", out->c_str());
  }
  if (c.json) std::cout << to_json(resp);
  else print_plan(resp);
  return resp.outcome() == v1::PLAN_OUTCOME_SUCCESS ? 0 : 1;
}

int cmd_assess(Client& c, const muons::cli::Args& a, const std::string& map) {
  v1::AssessTerrainRequest req;
  req.set_map(map);
  choose_vehicle(a, req);
  const auto poses = a.all("pose");
  if (poses.empty()) throw InputError("--pose", "give at least one --pose X,Y[,YAW]");
  for (const auto& p : poses) {
    const auto v = muons::cli::parse_list("--pose", p, 2, 3);
    auto* ap = req.add_poses();
    ap->set_x(v[0]);
    ap->set_y(v[1]);
    ap->set_yaw(v.size() > 2 ? v[2] : 0.0);
  }
  grpc::ClientContext ctx;
  c.prepare(ctx);
  v1::AssessTerrainResponse resp;
  const grpc::Status st = c.stub->AssessTerrain(&ctx, req, &resp);
  if (!st.ok()) return rpc_failed(st);
  if (c.json) {
    std::cout << to_json(resp);
    return 0;
  }
  for (int i = 0; i < resp.assessments_size(); ++i) {
    const auto& t = resp.assessments(i);
    std::printf("%8.2f %8.2f  %-11s z %7.2f  roll %6.3f  pitch %6.3f  roughness %.3f  %d points\n", req.poses(i).x(),
                req.poses(i).y(), t.reason().c_str(), t.pose().z(), t.pose().roll(), t.pose().pitch(), t.roughness(),
                t.points());
  }
  return 0;
}

int cmd_health(Client& c, const std::string& service) {
  auto stub = grpc::health::v1::Health::NewStub(c.channel);
  grpc::ClientContext ctx;
  c.prepare(ctx);
  grpc::health::v1::HealthCheckRequest req;
  req.set_service(service);
  grpc::health::v1::HealthCheckResponse resp;
  const grpc::Status st = stub->Check(&ctx, req, &resp);
  if (!st.ok()) return rpc_failed(st);
  if (c.json) std::cout << to_json(resp);
  else std::printf("%s\n", grpc::health::v1::HealthCheckResponse::ServingStatus_Name(resp.status()).c_str());
  return resp.status() == grpc::health::v1::HealthCheckResponse::SERVING ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (muons::cli::print_version_if_asked(argc, argv, "muons-client")) return 0;
    if (muons::cli::wants_help(argc, argv)) {
      std::cout << kUsage << "vehicle flags:\n" << muons::cli::kVehicleUsage;
      return 0;
    }
    std::set<std::string> value_options{"server", "token", "token-file", "tls-ca", "tls-server-name", "timeout",
                                        "name", "format", "frame", "start", "goal", "start-z", "goal-z", "params",
                                        "param-values", "seed", "time-budget", "out", "pose", "goal-tolerance",
                                        "good-enough", "birrt-iterations", "birrt-focus", "refine-time", "refine-evaluations",
                                        "w-turn", "w-terrain", "units", "box", "res", "heading", "headings", "z-from", "layer",
                                        "plan", "png", "geotiff", "geojson", "add", "origin", "remove-box", "remove-polygon",
                                        "expect-version", "versions-before", "keep-out"};
    value_options.merge(muons::cli::vehicle_options());
    muons::cli::Args a(argc, argv, value_options,
                       {"json", "tls", "drop-non-finite", "ground-only", "keep-outliers", "paper-mode", "stream", "allow-untraversable-start", "partial-extensions", "birrt-fixed-cap", "no-capability-search"}, true);
    const auto& pos = a.positional();
    if (pos.empty()) throw InputError("command", "missing (upload, maps, get, delete, update, plan, assess, assess-map, presets, profiles, put-profile, delete-profile, health)");
    const std::string cmd = pos[0];
    const auto arg = [&](const char* what) {
      if (pos.size() < 2) throw InputError(cmd, std::string("needs ") + what);
      return pos[1];
    };
    Client c;
    c.json = a.flag("json");
    const char* env_server = std::getenv("MUONS_SERVER");
    const std::string server = a.get("server").value_or(env_server ? env_server : "127.0.0.1:50051");
    if (auto t = a.get("token")) c.token = *t;
    else if (auto f = a.get("token-file")) c.token = muons::cli::trim(muons::cli::read_file(*f, "--token-file"));
    else if (const char* env = std::getenv("MUONS_TOKEN")) c.token = env;
    if (auto t = a.get("timeout")) {
      c.timeout_s = muons::cli::parse_positive("--timeout", *t, "s");
      if (c.timeout_s > 604800) throw InputError("--timeout", "must be at most 604800 s (a week), got " + *t);
    }
    std::shared_ptr<grpc::ChannelCredentials> creds = grpc::InsecureChannelCredentials();
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    if (a.flag("tls") || a.get("tls-ca")) {
      grpc::SslCredentialsOptions ssl;
      if (auto ca = a.get("tls-ca")) ssl.pem_root_certs = muons::cli::read_file(*ca, "--tls-ca");
      creds = grpc::SslCredentials(ssl);
      if (auto n = a.get("tls-server-name")) args.SetSslTargetNameOverride(*n);
    }
    c.channel = grpc::CreateCustomChannel(server, creds, args);
    c.stub = v1::PlanningService::NewStub(c.channel);

    if (cmd == "upload") return cmd_upload(c, a, arg("a FILE"));
    if (cmd == "plan") return cmd_plan(c, a, arg("a MAP (id or name)"));
    if (cmd == "assess") return cmd_assess(c, a, arg("a MAP (id or name)"));
    if (cmd == "assess-map") return cmd_assess_map(c, a, arg("a MAP (id or name)"));
    if (cmd == "update") return cmd_update(c, a, arg("a MAP (id or name)"));
    if (cmd == "health") return cmd_health(c, pos.size() > 1 ? pos[1] : "");
    grpc::ClientContext ctx;
    c.prepare(ctx);
    if (cmd == "maps") {
      v1::ListMapsResponse resp;
      const auto st = c.stub->ListMaps(&ctx, {}, &resp);
      if (!st.ok()) return rpc_failed(st);
      if (c.json) std::cout << to_json(resp);
      else if (resp.maps().empty()) std::printf("no maps\n");
      else for (const auto& m : resp.maps()) print_map(m);
      return 0;
    }
    if (cmd == "get" || cmd == "delete") {
      const std::string map = arg("a MAP (id or name)");
      if (cmd == "get") {
        v1::GetMapRequest req;
        req.set_map(map);
        v1::MapInfo info;
        const auto st = c.stub->GetMap(&ctx, req, &info);
        if (!st.ok()) return rpc_failed(st);
        if (c.json) std::cout << to_json(info);
        else print_map(info);
      } else {
        v1::DeleteMapRequest req;
        req.set_map(map);
        if (auto v = a.get("versions-before")) {
          const long long n = muons::cli::parse_int("--versions-before", *v);
          if (n < 1) throw InputError("--versions-before", "must be a version, 1 or more");
          req.set_versions_before(static_cast<uint64_t>(n));
        }
        v1::DeleteMapResponse resp;
        const auto st = c.stub->DeleteMap(&ctx, req, &resp);
        if (!st.ok()) return rpc_failed(st);
        if (c.json) std::cout << to_json(resp);
        else if (req.versions_before() > 0)
          std::printf("%s: versions before %llu deleted; versions kept %llu to %llu\n", resp.id().c_str(),
                      static_cast<unsigned long long>(req.versions_before()),
                      static_cast<unsigned long long>(resp.map().oldest_version()),
                      static_cast<unsigned long long>(resp.map().version()));
        else std::printf("deleted %s\n", resp.id().c_str());
      }
      return 0;
    }
    if (cmd == "profiles") {
      v1::ListVehicleProfilesResponse resp;
      const auto st = c.stub->ListVehicleProfiles(&ctx, {}, &resp);
      if (!st.ok()) return rpc_failed(st);
      if (c.json) std::cout << to_json(resp);
      else for (const auto& p : resp.profiles()) print_profile(p);
      return 0;
    }
    if (cmd == "put-profile") {
      const std::string path = arg("a profile FILE");
      for (const muons::VehicleProfile& p : muons::load_vehicle_profiles(path)) {
        v1::PutVehicleProfileRequest req;
        const auto parsed = google::protobuf::util::JsonStringToMessage(muons::vehicle_profile_json(p), req.mutable_profile());
        if (!parsed.ok()) throw InputError(path, std::string(parsed.message()));
        grpc::ClientContext put_ctx;
        c.prepare(put_ctx);
        v1::VehicleProfile stored;
        const auto st = c.stub->PutVehicleProfile(&put_ctx, req, &stored);
        if (!st.ok()) return rpc_failed(st);
        if (c.json) std::cout << to_json(stored);
        else std::printf("stored %s\n", stored.name().c_str());
      }
      return 0;
    }
    if (cmd == "delete-profile") {
      v1::DeleteVehicleProfileRequest req;
      req.set_name(arg("a profile NAME"));
      v1::DeleteVehicleProfileResponse resp;
      const auto st = c.stub->DeleteVehicleProfile(&ctx, req, &resp);
      if (!st.ok()) return rpc_failed(st);
      if (!c.json) std::printf("deleted %s\n", req.name().c_str());
      return 0;
    }
    if (cmd == "presets") {
      v1::ListParameterSetsResponse resp;
      const auto st = c.stub->ListParameterSets(&ctx, {}, &resp);
      if (!st.ok()) return rpc_failed(st);
      if (c.json) {
        std::cout << to_json(resp);
        return 0;
      }
      std::printf("%-5s %8s %6s %8s %6s %8s %7s %7s\n", "name", "r_bi", "k", "r_rrt*", "alpha", "N_max", "d_max", "d_min");
      for (const auto& s : resp.sets()) {
        const auto& v = s.values();
        std::printf("%-5s %8.2f %6.3f %8.2f %6.2f %8.2f %7.2f %7.2f\n", s.name().c_str(), v.r_exp_birrt(), v.k(),
                    v.r_exp_rrtstar(), v.alpha(), v.n_max_avg(), v.delta_max(), v.delta_min());
      }
      return 0;
    }
    throw InputError("command", "unknown command '" + cmd + "' (see --help)");
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-client: error: %s\n", e.what());
    return 2;
  }
}
