#include "trial.hpp"

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "muons/error.hpp"
#include "muons/plan_json.hpp"
#include "muons/terrain_assessor.hpp"
#include "muons/v1/planning.grpc.pb.h"
#include "dry_run.hpp"

namespace muons::sim {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

std::runtime_error rpc_error(const char* what, const grpc::Status& st) {
  return std::runtime_error(std::string(what) + " failed: " + st.error_message() + " (status " +
                            std::to_string(static_cast<int>(st.error_code())) + ")");
}

// Where the polyline `path` (xy, two points or more) comes nearest p: segment i, the fraction t
// along it, and the distance.
struct Nearest {
  std::size_t seg = 0;
  double t = 0, dist = 1e18;
};
Nearest nearest_on(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p) {
  Nearest n;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d d = path[i + 1] - path[i];
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - path[i]).dot(d) / len2, 0.0, 1.0) : 0.0;
    const double dist = (p - path[i] - t * d).norm();
    if (dist < n.dist) n = {i, t, dist};
  }
  return n;
}

// Distance from p to the polyline `path` (xy).
double cross_track(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p) { return nearest_on(path, p).dist; }

// The stretch of `path` from its point nearest p to `ahead` m further along it (shorter at the
// path's end): where a live plan starts, and the way there.
std::vector<Eigen::Vector2d> stretch_ahead(const std::vector<Eigen::Vector2d>& path, const Eigen::Vector2d& p, double ahead) {
  if (path.size() < 2) return path;
  const Nearest n = nearest_on(path, p);
  Eigen::Vector2d here = path[n.seg] + n.t * (path[n.seg + 1] - path[n.seg]);
  std::vector<Eigen::Vector2d> out{here};
  for (std::size_t j = n.seg + 1; j < path.size() && ahead > 0; ++j) {
    const double len = (path[j] - here).norm();
    if (len >= ahead) {
      out.push_back(here + (path[j] - here) * (ahead / len));
      return out;
    }
    out.push_back(path[j]);
    ahead -= len;
    here = path[j];
  }
  return out;
}

// The vehicle a plan response says it was judged for, read through the profile JSON (whose
// names are VehicleLimits'); none from a server that does not say.
std::optional<VehicleModel> response_vehicle(const v1::PlanResponse& resp) {
  if (!resp.has_vehicle()) return std::nullopt;
  std::string json;
  google::protobuf::util::JsonPrintOptions o;
  o.preserve_proto_field_names = true;
  (void)google::protobuf::util::MessageToJsonString(resp.vehicle(), &json, o);
  return parse_vehicle_profile(R"({"name": "plan", "vehicle": )" + json + "}", "PlanResponse.vehicle").vehicle;
}

// The vehicle a trial's plans would be judged for, where no response says (the straight line,
// an older server): the request's, else its server profile's when that is built in with the
// fields the request overrides, else the paper's (the profile requests name when the trial
// names none).
VehicleModel request_vehicle(const TrialRequest& req) {
  if (req.vehicle) return *req.vehicle;
  const VehicleProfile* p = find_builtin_profile(req.server_profile.empty() ? "husky-paper" : req.server_profile);
  VehicleModel v = p ? p->vehicle : VehicleModel{};
  for (const auto& [name, value] : req.vehicle_fields) {
    double* slot = vehicle_field(v, name);
    if (!slot) throw InputError("vehicle", "no vehicle field named " + name);  // as a plan request says
    *slot = value;
  }
  return v;
}

// Streams a file as uploads and updates take it: the header message, then the bytes in 1 MB
// chunks; the call's status.
template <class Request, class Writer>
grpc::Status stream_file(Writer& w, const Request& header, const std::string& bytes) {
  w.Write(header);
  for (std::size_t off = 0; off < bytes.size(); off += 1 << 20) {
    Request c;
    c.set_chunk(bytes.substr(off, 1 << 20));
    if (!w.Write(c)) break;
  }
  w.WritesDone();
  return w.Finish();
}

// Where a drive ended and what TA says there, for the vehicle the trial planned for.
TrialRecord::Forensics explain_failure(const World& world, const std::vector<Eigen::Vector2d>& path, const DriveResult& dr,
                                       const VehicleModel& vehicle) {
  TrialRecord::Forensics f;
  f.set = true;
  const HuskyState& s = dr.final_state;
  f.x = s.x;
  f.y = s.y;
  f.cross_track = cross_track(path, {s.x, s.y});
  f.in_corridor = f.cross_track <= vehicle.width / 2;
  if (world.map) {
    const TerrainAssessor ta(world.map, vehicle);
    const Assessment a = ta.assess(s.x, s.y, s.yaw, s.z + vehicle.patch_band);  // base_link is ~0.13 m above the ground
    f.ta_reason = ta_reason_name(a.reason);
    f.roll = a.pose.roll;
    f.pitch = a.pose.pitch;
    f.roughness = a.roughness;
  }
  return f;
}

// A live trial's own copy of the map on the server, deleted when the trial ends however it
// ends (a delete that fails leaves the copy behind, never fails the trial).
class LiveMapCopy {
 public:
  LiveMapCopy(PlanningClient& client, const World& world) : client_(client) {
    static std::atomic<uint64_t> next{0};
    id_ = client.upload_map(world, world.map_key + "-live-" + std::to_string(getpid()) + "-" + std::to_string(next++));
  }
  ~LiveMapCopy() {
    try {
      client_.delete_map(id_);
    } catch (const std::exception&) {
    }
  }
  LiveMapCopy(const LiveMapCopy&) = delete;
  LiveMapCopy& operator=(const LiveMapCopy&) = delete;
  const std::string& id() const { return id_; }

 private:
  PlanningClient& client_;
  std::string id_;
};

}  // namespace

struct PlanningClient::Impl {
  std::unique_ptr<v1::PlanningService::Stub> stub;
  std::string token;
  void prepare(grpc::ClientContext& ctx, double seconds) const {
    if (!token.empty()) ctx.AddMetadata("authorization", "Bearer " + token);
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(static_cast<long>(seconds * 1000)));
  }
};

PlanningClient::PlanningClient(const std::string& address, std::string token) : impl_(std::make_unique<Impl>()) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  impl_->stub = v1::PlanningService::NewStub(grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
  impl_->token = std::move(token);
}

PlanningClient::~PlanningClient() = default;

std::string PlanningClient::ensure_map(const World& world) {
  {
    grpc::ClientContext ctx;
    impl_->prepare(ctx, 30);
    v1::ListMapsResponse maps;
    const grpc::Status st = impl_->stub->ListMaps(&ctx, {}, &maps);
    if (!st.ok()) throw rpc_error("ListMaps", st);
    for (const auto& m : maps.maps())
      if (m.name() == world.map_key) return m.id();
  }
  return upload_map(world, world.map_key);
}

std::string PlanningClient::upload_map(const World& world, const std::string& name) {
  std::ifstream in(world.map_path, std::ios::binary);
  if (!in) throw InputError(world.map_path, "cannot read the map");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  grpc::ClientContext ctx;
  impl_->prepare(ctx, 600);
  v1::MapInfo info;
  auto w = impl_->stub->UploadMap(&ctx, &info);
  v1::UploadMapRequest h;
  h.mutable_header()->set_name(name);
  h.mutable_header()->set_format(v1::MAP_FORMAT_PCD);
  h.mutable_header()->set_frame("sim");
  const grpc::Status st = stream_file(*w, h, bytes);
  if (!st.ok()) throw rpc_error("UploadMap", st);
  return info.id();
}

namespace {

// The vehicle a request is judged for, as the trial says: its server profile and the fields it
// overrides, or the trial's own vehicle on the paper's base (unset fields the paper's).
template <class Request>
void set_vehicle(const TrialRequest& request, Request& req) {
  if (!request.server_profile.empty()) {
    req.set_vehicle_profile(request.server_profile);
    v1::VehicleLimits* limits = req.mutable_vehicle();
    for (const auto& [name, value] : request.vehicle_fields) {
      const auto* field = limits->GetDescriptor()->FindFieldByName(name);
      if (!field || field->cpp_type() != google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE)
        throw InputError("vehicle", "no vehicle field named " + name);
      limits->GetReflection()->SetDouble(limits, field, value);
    }
    return;
  }
  req.set_vehicle_profile("husky-paper");
  if (!request.vehicle) return;
  const VehicleModel& v = *request.vehicle;
  v1::VehicleLimits* limits = req.mutable_vehicle();
  limits->set_roll_limit(v.roll_limit);
  limits->set_pitch_min(v.pitch_min);
  limits->set_pitch_max(v.pitch_max);
  limits->set_roughness_limit(v.roughness_limit);
  limits->set_length(v.length);
  limits->set_width(v.width);
  if (v.ground_clearance > 0) limits->set_ground_clearance(v.ground_clearance);
  if (v.tracking_margin > 0) limits->set_tracking_margin(v.tracking_margin);
  if (v.drift_margin > 0) limits->set_drift_margin(v.drift_margin);
  if (v.slide_per_roll > 0) limits->set_slide_per_roll(v.slide_per_roll);
  if (v.ta_cost_limit > 0) limits->set_ta_cost_limit(v.ta_cost_limit);
  if (v.rough_climb_base > 0) {
    limits->set_rough_climb_base(v.rough_climb_base);
    limits->set_rough_climb_loss(v.rough_climb_loss);
  }
}

// Binary PCD of the points (x y z float32), as the service reads uploads and scans.
std::string pcd_bytes(const PointList& pts) {
  std::ostringstream o;
  o << "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " << pts.size()
    << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << pts.size() << "\nDATA binary\n";
  std::string out = o.str();
  for (const Point& p : pts) out.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  return out;
}

}  // namespace

PlanningClient::Update PlanningClient::update_map(const std::string& map_id, const PointList& scan,
                                                  const Eigen::Vector3d& sensor) {
  const std::string bytes = pcd_bytes(scan);
  grpc::ClientContext ctx;
  impl_->prepare(ctx, 600);
  v1::UpdateMapResponse resp;
  const auto t0 = Clock::now();
  auto w = impl_->stub->UpdateMap(&ctx, &resp);
  v1::UpdateMapRequest h;
  v1::MapUpdateHeader* header = h.mutable_header();
  header->set_map(map_id);
  header->set_add_format(v1::MAP_FORMAT_PCD);
  header->mutable_sensor_origin()->set_x(sensor.x());
  header->mutable_sensor_origin()->set_y(sensor.y());
  header->mutable_sensor_origin()->set_z(sensor.z());
  const grpc::Status st = stream_file(*w, h, bytes);
  if (!st.ok()) throw rpc_error("UpdateMap", st);
  return {resp.map().version(), resp.added(), ms_since(t0)};
}

void PlanningClient::delete_map(const std::string& map_id) {
  grpc::ClientContext ctx;
  impl_->prepare(ctx, 60);
  v1::DeleteMapRequest req;
  req.set_map(map_id);
  v1::DeleteMapResponse resp;
  const grpc::Status st = impl_->stub->DeleteMap(&ctx, req, &resp);
  if (!st.ok()) throw rpc_error("DeleteMap", st);
}

PlanningClient::Plan PlanningClient::plan(const std::string& map_id, const Mission& m, const TrialRequest& request) {
  const std::optional<PlannerParameters>& values = request.values;
  const double time_budget_s = request.time_budget_s;
  const auto send = [&](const v1::PlanRequest& req) {
    grpc::ClientContext ctx;
    impl_->prepare(ctx, time_budget_s > 0 ? time_budget_s + 60 : 3600);
    v1::PlanResponse resp;
    const auto t0 = Clock::now();
    const grpc::Status st = impl_->stub->Plan(&ctx, req, &resp);
    Plan out;
    out.wall_ms = ms_since(t0);
    if (!st.ok()) throw rpc_error("Plan", st);
    out.outcome = v1::PlanOutcome_Name(resp.outcome()).substr(std::string("PLAN_OUTCOME_").size());
    out.message = resp.message();
    for (const auto& w : resp.waypoints()) out.waypoints.emplace_back(w.x(), w.y(), w.z());
    out.planning_ms = resp.planning_time_ms();
    out.length = resp.path_length_m();
    out.start_forgiven = resp.start_forgiven();
    out.at_capability = resp.at_capability();
    if (resp.has_path_terrain()) {
      out.mean_ta_cost = resp.path_terrain().mean_ta_cost();
      out.max_ta_cost = resp.path_terrain().max_ta_cost();
    }
    out.vehicle = response_vehicle(resp);
    const auto& p = resp.parameters();
    out.params = {p.r_exp_birrt(), p.k(), p.r_exp_rrtstar(), p.alpha(), p.n_max_avg(), p.delta_max(), p.delta_min()};
    return out;
  };
  v1::PlanRequest req;
  req.set_map(map_id);
  for (const KeepOutZone& z : request.keep_out) {
    v1::KeepOutZone* zone = req.add_keep_out();
    zone->set_x(z.x);
    zone->set_y(z.y);
    zone->set_radius(z.radius);
  }
  req.mutable_start()->set_x(m.sx);
  req.mutable_start()->set_y(m.sy);
  req.mutable_goal()->set_x(m.gx);
  req.mutable_goal()->set_y(m.gy);
  if (values) {
    auto* v = req.mutable_values();
    v->set_r_exp_birrt(values->r_exp_birrt);
    v->set_k(values->k);
    v->set_r_exp_rrtstar(values->r_exp_rrtstar);
    v->set_alpha(values->alpha);
    v->set_n_max_avg(values->n_max_avg);
    v->set_delta_max(values->delta_max);
    v->set_delta_min(values->delta_min);
  } else {
    req.set_preset(request.preset);
  }
  req.set_seed(request.seed);
  req.set_time_budget_s(time_budget_s);
  req.set_paper_mode(request.paper_mode);
  if (!request.server_profile.empty()) {
    // A client without options: the server's profile, and only what the trial sets.
    set_vehicle(request, req);
    if (request.goal_tolerance_m > 0) req.set_goal_tolerance_m(request.goal_tolerance_m);
    if (request.partial_extensions) req.set_partial_extensions(true);
    if (request.birrt_max_iterations > 0) req.set_birrt_max_iterations(request.birrt_max_iterations);
    if (request.birrt_focus_iterations) req.set_birrt_focus_iterations(*request.birrt_focus_iterations);
    if (request.refine_time_s > 0) req.set_refine_time_s(request.refine_time_s);
    if (request.refine_evaluations > 0) req.set_refine_evaluations(request.refine_evaluations);
    if (request.w_turn > 0) req.set_w_turn(request.w_turn);
    if (request.w_terrain > 0) req.set_w_terrain(request.w_terrain);
    if (request.allow_untraversable_start) req.set_allow_untraversable_start(true);
    if (request.no_capability_search) req.set_search_at_capability(false);
    return send(req);
  }
  // The trial's vehicle and options are all explicit, on the paper's base: unset fields (and
  // birrt_max_iterations 0) mean the paper's values, as in the study's campaign files.
  set_vehicle(request, req);
  req.set_goal_tolerance_m(request.goal_tolerance_m);
  req.set_partial_extensions(request.partial_extensions);
  req.set_birrt_max_iterations(request.birrt_max_iterations);
  if (request.birrt_focus_iterations) req.set_birrt_focus_iterations(*request.birrt_focus_iterations);
  req.set_refine_time_s(request.refine_time_s);
  req.set_refine_evaluations(request.refine_evaluations);
  req.set_w_turn(request.w_turn);
  req.set_w_terrain(request.w_terrain);
  req.set_allow_untraversable_start(request.allow_untraversable_start);
  return send(req);
}

bool PlanningClient::path_passes(const std::string& map_id, const std::vector<Eigen::Vector2d>& path,
                                 const TrialRequest& request) {
  v1::AssessTerrainRequest req;
  req.set_map(map_id);
  set_vehicle(request, req);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d d = path[i + 1] - path[i];
    const double len = d.norm();
    if (len < 1e-9) continue;
    const double yaw = std::atan2(d.y(), d.x());
    for (double t = 0; t < len; t += kPathCheckStep) {
      v1::AssessPose* pose = req.add_poses();
      pose->set_x(path[i].x() + d.x() * t / len);
      pose->set_y(path[i].y() + d.y() * t / len);
      pose->set_yaw(yaw);
    }
  }
  if (req.poses().empty()) return true;
  grpc::ClientContext ctx;
  impl_->prepare(ctx, 60);
  v1::AssessTerrainResponse resp;
  const grpc::Status st = impl_->stub->AssessTerrain(&ctx, req, &resp);
  if (!st.ok()) throw rpc_error("AssessTerrain", st);
  for (const auto& a : resp.assessments())
    if (!a.traversable()) return false;
  return true;
}


void PlanningClient::put_profile(const VehicleProfile& profile) {
  v1::PutVehicleProfileRequest req;
  const auto parsed = google::protobuf::util::JsonStringToMessage(vehicle_profile_json(profile), req.mutable_profile());
  if (!parsed.ok()) throw InputError("--vehicle", profile.name + ": " + std::string(parsed.message()));
  grpc::ClientContext ctx;
  impl_->prepare(ctx, 60);
  v1::VehicleProfile out;
  const grpc::Status st = impl_->stub->PutVehicleProfile(&ctx, req, &out);
  if (!st.ok()) throw rpc_error("PutVehicleProfile", st);
}

void TrialRequest::validate_weak_friction(double f, const std::string& field) {
  if (!std::isfinite(f) || f < 0 || f > 1)
    throw InputError(field, "must be in (0, 1] (the weaker twin's tyre-ground friction; 0: the default 0.8)");
}

void TrialRequest::validate_start_offsets(const std::vector<double>& offsets, const std::string& field) {
  for (double d : offsets)
    if (!std::isfinite(d) || d <= 0 || d > kMaxStartOffset)
      throw InputError(field, "each offset must be in (0, " + std::to_string(kMaxStartOffset).substr(0, 3) +
                                  "] m (to either side of the plan's first segment), got " + std::to_string(d));
}

void TrialRequest::validate_min_progress(double m, const std::string& field) const {
  const double most = drive.pursuit.speed * drive.progress_window;
  if (!std::isfinite(m) || m < 0 || m >= most) {
    std::ostringstream o;
    o << "must be in [0, " << most << ") m (covered in every " << drive.progress_window << " s of a dry run at the tracker's "
      << drive.pursuit.speed << " m/s; 0: only a stall fails one), got " << m;
    throw InputError(field, o.str());
  }
}

int TrialRequest::dry_runs() const {
  return drives_per_ground(dry_run_vehicles().size(), dry_run_start_offsets.size()) * (dry_run_sharpen > 0 ? 2 : 1);
}

void TrialRequest::validate_vehicle_field(double VehicleModel::*field, double value, const std::string& name) {
  VehicleModel check;
  check.*field = value;
  try {
    check.validate();
  } catch (const InputError& e) {
    throw InputError(name, e.problem());
  }
}

void TrialRequest::validate_sharpen(double s, const std::string& field) {
  if (!std::isfinite(s) || s < 0 || s > kMaxSharpen) {
    std::ostringstream o;
    o << "must be in [0, " << kMaxSharpen << "] (0: dry runs on the map's heightmap only; 1: its blur undone), got " << s;
    throw InputError(field, o.str());
  }
}

void TrialRequest::validate_keep_out(double r, const std::string& field) {
  if (!std::isfinite(r) || r < 0 || r > kMaxKeepOut) {
    std::ostringstream o;
    o << "must be in [0, " << kMaxKeepOut << "] (m; 0: no zones, a failed plan is only asked for again), got " << r;
    throw InputError(field, o.str());
  }
}

void TrialRequest::validate_live_scan_every(double m, const std::string& field) {
  if (!std::isfinite(m) || (m != 0 && (m < kMinLiveScanEvery || m > kMaxLiveScanEvery))) {
    std::ostringstream o;
    o << "must be 0 (no live mapping) or in [" << kMinLiveScanEvery << ", " << kMaxLiveScanEvery
      << "] m (driven between two scans), got " << m;
    throw InputError(field, o.str());
  }
}

void TrialRequest::validate_dry_run_plans(int n, const std::string& field) {
  if (n < 0 || n > kMaxDryRunPlans)
    throw InputError(field, "must be in [0, " + std::to_string(kMaxDryRunPlans) + "] (0: no dry runs, the paper's trial)");
}

void TrialRequest::require_dry_runs(bool used, int dry_run_plans, const std::string& field,
                                    const std::string& plans_field) {
  if (used && dry_run_plans == 0) throw InputError(field, "needs " + plans_field + " >= 1 (there are no dry runs)");
}

void TrialRequest::validate_cautious_margin(double m, const std::string& field) {
  if (!std::isfinite(m) || m < 0 || m > 1) {
    std::ostringstream o;
    o << "must be in (0, 1] (the share of the measured capability the cautious replans allow; 0: off), got " << m;
    throw InputError(field, o.str());
  }
}

TrialRequest cautious_request(TrialRequest attempt, const VehicleModel& cautious) {
  attempt.no_capability_search = true;
  if (!attempt.server_profile.empty()) {
    attempt.vehicle_fields.insert(attempt.vehicle_fields.end(), {{"roll_limit", cautious.roll_limit},
                                                                 {"pitch_min", cautious.pitch_min},
                                                                 {"pitch_max", cautious.pitch_max},
                                                                 {"roughness_limit", cautious.roughness_limit},
                                                                 {"ground_clearance", cautious.ground_clearance}});
    return attempt;
  }
  VehicleModel v = attempt.vehicle.value_or(VehicleModel{});
  v.roll_limit = cautious.roll_limit;
  v.pitch_min = cautious.pitch_min;
  v.pitch_max = cautious.pitch_max;
  v.roughness_limit = cautious.roughness_limit;
  v.ground_clearance = cautious.ground_clearance;
  attempt.vehicle = v;
  return attempt;
}

PlanningClient::Plan cautious_first(const std::function<PlanningClient::Plan(bool cautious)>& ask) {
  PlanningClient::Plan cautious = ask(true);
  cautious.cautious = true;
  if (cautious.outcome == "SUCCESS") return cautious;
  PlanningClient::Plan own = ask(false);
  own.planning_ms += cautious.planning_ms;
  own.wall_ms += cautious.wall_ms;
  return own;
}

std::optional<KeepOutZone> dry_run_keep_out_zone(const Eigen::Vector2d& stopped, const Mission& m, double radius) {
  if (radius <= 0) return std::nullopt;
  const VehicleModel husky;  // its footprint
  const double clear = radius + std::hypot(husky.length, husky.width) / 2;
  if (std::hypot(stopped.x() - m.sx, stopped.y() - m.sy) <= clear || std::hypot(stopped.x() - m.gx, stopped.y() - m.gy) <= clear)
    return std::nullopt;
  return KeepOutZone{stopped.x(), stopped.y(), radius};
}

PlanChoice choose_plan(int dry_run_plans, int dry_runs, const std::function<PlanningClient::Plan(int k)>& plan_k,
                       const std::function<int(const std::vector<Eigen::Vector2d>&)>& dry_run) {
  PlanChoice c;
  for (int k = 0; k < std::max(1, dry_run_plans); ++k) {
    PlanningClient::Plan p = plan_k(k);
    ++c.plans;
    c.pt_ms += p.planning_ms;
    c.wall_ms += p.wall_ms;
    if (p.outcome != "SUCCESS") {
      if (!c.first_failed) c.first_failed = std::move(p);
      continue;
    }
    std::vector<Eigen::Vector2d> xy;
    for (const auto& w : p.waypoints) xy.emplace_back(w.x(), w.y());
    int passed = dry_runs;
    if (dry_run_plans > 0) {
      const auto t0 = Clock::now();
      passed = dry_run(xy);
      c.dry_run_wall_ms += ms_since(t0);
    }
    if (!c.driven || passed > c.dry_runs_passed) {
      c.driven = std::move(p);
      c.driven_plan = k + 1;
      c.dry_runs_passed = dry_run_plans > 0 ? passed : -1;
      c.path = std::move(xy);
    }
    if (passed >= dry_runs) break;
  }
  return c;
}

TrialRecord run_trial(PlanningClient& client, const World& world, const std::string& map_id, int mission,
                      const TrialRequest& req) {
  if (mission < 1 || mission > static_cast<int>(world.missions.size()))
    throw InputError("mission", "must be in [1, " + std::to_string(world.missions.size()) + "]");
  TrialRequest::validate_live_scan_every(req.live_scan_every, "live_scan_every");
  const Mission& m = world.missions[mission - 1];
  TrialRecord r;
  r.terrain = world.spec.terrain.name;
  r.terrain_seed = world.spec.terrain.realization;
  r.map_checksum = world.map_checksum;
  r.mission = mission;
  r.sx = m.sx, r.sy = m.sy, r.gx = m.gx, r.gy = m.gy;
  r.distance = m.distance();
  r.reference_length = m.reference_length;
  r.seed = req.seed;
  std::vector<Eigen::Vector2d> path;
  std::optional<VehicleModel> judged_for;  // the driven plan's vehicle, as its response says
  // Judged at the mission's goal, also when a plan ends short of it (a goal tolerance).
  DriveOptions drive = req.drive;
  drive.goal = Eigen::Vector2d(m.gx, m.gy);
  validate_recoveries(drive.recovery.attempts, "drive_recoveries");  // the judged drive's; dry runs make none
  if (req.straight_line) {
    r.preset = "straight-line";
    r.plan_outcome = "-";
    path = {{m.sx, m.sy}, {m.gx, m.gy}};
    r.planned = {{m.sx, m.sy, world.terrain.height(m.sx, m.sy)}, {m.gx, m.gy, world.terrain.height(m.gx, m.gy)}};
    r.planned_length = r.distance;
  } else {
    r.preset = req.values ? "custom" : req.preset;
    TrialRequest::validate_dry_run_plans(req.dry_run_plans, "dry_run_plans");
    if (req.dry_run_plans > 0 && !world.map_ground) throw InputError("dry_run_plans", "the world has no map to dry-run on");
    TrialRequest::validate_start_offsets(req.dry_run_start_offsets, "dry_run_start_offsets");
    TrialRequest::require_dry_runs(!req.dry_run_start_offsets.empty(), req.dry_run_plans, "dry_run_start_offsets",
                                   "dry_run_plans");
    req.validate_min_progress(req.dry_run_min_progress, "dry_run_min_progress");
    TrialRequest::require_dry_runs(req.dry_run_min_progress > 0, req.dry_run_plans, "dry_run_min_progress",
                                   "dry_run_plans");
    TrialRequest::validate_sharpen(req.dry_run_sharpen, "dry_run_sharpen");
    TrialRequest::require_dry_runs(req.dry_run_sharpen > 0, req.dry_run_plans, "dry_run_sharpen", "dry_run_plans");
    TrialRequest::validate_keep_out(req.dry_run_keep_out, "dry_run_keep_out");
    TrialRequest::require_dry_runs(req.dry_run_keep_out > 0, req.dry_run_plans, "dry_run_keep_out", "dry_run_plans");
    TrialRequest::require_dry_runs(req.dry_run_every_drive, req.dry_run_plans, "dry_run_every_drive", "dry_run_plans");
    TrialRequest::require_dry_runs(req.dry_run_cautious_vehicle.has_value(), req.dry_run_plans, "dry_run_cautious_margin",
                                   "dry_run_plans");
    TrialRequest::require_dry_runs(req.dry_run_hole_fill != HoleFill::Mean, req.dry_run_plans, "dry_run_hole_fill",
                                   "dry_run_plans");
    const std::vector<HuskyParams> vehicles = dry_run_vehicles(HuskyParams{}, req.dry_run_weak_friction);
    // A plan must pass on every ground: the map's heightmap, then (dry_run_sharpen) it sharpened.
    std::optional<DryRunGrounds> ground_set;
    if (req.dry_run_plans > 0) ground_set.emplace(*world.map_ground, *world.map, req.dry_run_hole_fill, req.dry_run_sharpen);
    const std::vector<const Heightmap*> grounds = ground_set ? ground_set->all() : std::vector<const Heightmap*>{};
    // Where failed dry runs stopped: the next plans keep out (dry_run_keep_out).
    std::vector<KeepOutZone> zones = req.keep_out;
    bool dry_run_failed = false;  // the next plan is asked cautiously first (dry_run_cautious_vehicle)
    PlanChoice c = choose_plan(
        req.dry_run_plans, req.dry_runs(),
        [&](int k) {
          TrialRequest attempt = req;
          attempt.seed = req.seed + static_cast<uint64_t>(k);
          attempt.keep_out = zones;
          if (!dry_run_failed || !req.dry_run_cautious_vehicle) return client.plan(map_id, m, attempt);
          return cautious_first([&](bool cautious) {
            return client.plan(map_id, m, cautious ? cautious_request(attempt, *req.dry_run_cautious_vehicle) : attempt);
          });
        },
        [&](const std::vector<Eigen::Vector2d>& xy) {
          Eigen::Vector2d stopped = Eigen::Vector2d::Zero();
          const int passed =
              req.dry_run_every_drive
                  ? dry_run_every_drive(grounds, xy, vehicles, drive, req.dry_run_start_offsets,
                                        req.dry_run_min_progress, &stopped)
                  : dry_run(grounds, xy, vehicles, drive, req.dry_run_start_offsets, req.dry_run_min_progress, &stopped);
          if (passed < req.dry_runs()) {
            dry_run_failed = true;
            if (const auto zone = dry_run_keep_out_zone(stopped, m, req.dry_run_keep_out)) zones.push_back(*zone);
          }
          return passed;
        });
    r.plans = c.plans;
    r.driven_plan = c.driven_plan;
    r.driven_cautious = c.driven && c.driven->cautious;
    r.dry_runs_passed = c.dry_runs_passed;
    r.pt_ms = c.pt_ms;
    r.plan_wall_ms = c.wall_ms;
    r.dry_run_wall_ms = c.dry_run_wall_ms;
    path = std::move(c.path);
    const bool driven = c.driven.has_value();
    const PlanningClient::Plan& p = driven ? *c.driven : *c.first_failed;
    r.params = p.params;
    r.plan_outcome = p.outcome;
    r.start_forgiven = p.start_forgiven;
    r.at_capability = p.at_capability;
    r.planned_length = p.length;
    r.planned = p.waypoints;
    if (!driven) {
      r.outcome = "plan_failed";
      r.failure_reason = p.outcome + (p.message.empty() ? "" : ": " + p.message);
      return r;
    }
    judged_for = p.vehicle;
    r.planned_mean_ta_cost = p.mean_ta_cost;
    r.planned_max_ta_cost = p.max_ta_cost;
  }
  // Live mapping: scans go to the trial's copy of the map and the Husky plans again on them.
  std::vector<std::vector<Eigen::Vector2d>> driven{path};  // the first plan, then each that replaced it
  std::optional<LiveMapCopy> copy;
  std::optional<LidarScanner> scanner;
  double live_wall_ms = 0;
  DriveHook hook;
  if (req.live_scan_every > 0 && !req.straight_line) {
    copy.emplace(client, world);
    LidarModel lidar = world.spec.lidar.lidar;
    lidar.mount_height = TrialRequest::kLiveScanHeight;
    scanner.emplace(world.terrain, lidar, world.spec.lidar.voxel, world.spec.lidar.embree_config);
    hook.every = req.live_scan_every;
    hook.call = [&](const HuskyState& s) -> std::optional<std::vector<Eigen::Vector2d>> {
      if (!world.terrain.contains(s.x, s.y)) return std::nullopt;  // the drive ends off the map
      const auto t_live = Clock::now();
      Eigen::Vector3d sensor;
      const PointList scan = scanner->scan(s.x, s.y, &sensor);
      if (scan.empty()) return std::nullopt;
      const PlanningClient::Update u = client.update_map(copy->id(), scan, sensor);
      ++r.live_updates;
      r.live_update_ms += u.wall_ms;
      r.live_map_version = u.version;
      // The plan starts kLiveSpliceAhead m ahead on the path driven, which is kept up to there:
      // the planner knows no heading, and a plan from where the Husky stands may begin behind it.
      std::vector<Eigen::Vector2d> xy = stretch_ahead(driven.back(), {s.x, s.y}, TrialRequest::kLiveSpliceAhead);
      const Eigen::Vector2d from_xy = xy.back();
      const bool near_end = (from_xy - driven.back().back()).norm() < 1e-6 ||
                            std::hypot(from_xy.x() - m.gx, from_xy.y() - m.gy) <= drive.goal_tolerance;
      // The rest of the path, from where a plan would start: still good on this version?
      const std::vector<Eigen::Vector2d> rest = stretch_ahead(driven.back(), from_xy, 1e18);
      if (near_end || client.path_passes(copy->id(), rest, req)) {
        live_wall_ms += ms_since(t_live);
        return std::nullopt;
      }
      Mission from = m;
      from.sx = from_xy.x(), from.sy = from_xy.y();
      TrialRequest again = req;
      again.seed = req.seed + 1000 * static_cast<uint64_t>(r.live_updates);  // apart from the dry runs' seed + k
      again.allow_untraversable_start = true;  // the Husky will stand there
      const PlanningClient::Plan p = client.plan(copy->id(), from, again);
      ++r.live_replans;
      r.pt_ms += p.planning_ms;
      r.plan_wall_ms += p.wall_ms;
      live_wall_ms += ms_since(t_live);
      if (p.outcome != "SUCCESS" || p.waypoints.size() < 2) return std::nullopt;
      // A plan that turns back where it begins is not taken: the tracker would turn on the spot.
      const Eigen::Vector2d along = xy.back() - xy[xy.size() - 2];
      std::size_t k = 1;
      while (k + 1 < p.waypoints.size() && (p.waypoints[k].head<2>() - from_xy).norm() < 0.5) ++k;
      if (along.norm() > 1e-6 && along.dot(p.waypoints[k].head<2>() - from_xy) < 0) return std::nullopt;
      for (std::size_t i = 1; i < p.waypoints.size(); ++i) xy.emplace_back(p.waypoints[i].x(), p.waypoints[i].y());
      ++r.live_replans_driven;
      driven.push_back(xy);
      return xy;
    };
  }
  const auto t0 = Clock::now();
  const DriveResult dr = drive_plan(world.terrain, HuskyParams{}, path, drive, hook);
  r.drive_wall_ms = ms_since(t0) - live_wall_ms;
  r.outcome = drive_outcome_name(dr.outcome);
  if (dr.outcome != DriveOutcome::Success) r.failure_reason = r.outcome;
  r.tpl = dr.traversed;
  r.excess = dr.traversed - r.distance;
  r.excess_over_reference = dr.traversed - r.reference_length;
  r.drive_time_s = dr.time_s;
  r.recoveries = dr.recoveries;
  r.trajectory = dr.trajectory;
  // From the paths driven (with live replans the trajectory follows several).
  for (const auto& p : dr.trajectory) {
    double d = 1e18;
    for (const auto& xy : driven) d = std::min(d, cross_track(xy, p.head<2>()));
    r.max_cross_track = std::max(r.max_cross_track, d);
  }
  if (dr.outcome != DriveOutcome::Success)
    r.failure = explain_failure(world, driven.back(), dr, judged_for ? *judged_for : request_vehicle(req));
  return r;
}

std::string trial_json(const TrialRecord& r, bool keep_paths) {
  std::ostringstream o;
  o.precision(6);
  const auto path = [&](const std::vector<Eigen::Vector3d>& pts) {
    o << "[";
    for (std::size_t i = 0; i < pts.size(); ++i)
      o << (i ? ", " : "") << "[" << pts[i].x() << ", " << pts[i].y() << ", " << pts[i].z() << "]";
    o << "]";
  };
  const PlannerParameters& p = r.params;
  o << "{\"terrain\": \"" << r.terrain << "\", \"terrain_seed\": " << r.terrain_seed << ", \"map_checksum\": \""
    << r.map_checksum << "\", \"mission\": " << r.mission << ", \"start\": [" << r.sx << ", " << r.sy << "], \"goal\": ["
    << r.gx << ", " << r.gy << "], \"distance_m\": " << r.distance << ", \"reference_length_m\": " << r.reference_length
    << ", \"preset\": \"" << r.preset
    << "\", \"parameters\": {\"r_exp_birrt\": " << p.r_exp_birrt << ", \"k\": " << p.k << ", \"r_exp_rrtstar\": "
    << p.r_exp_rrtstar << ", \"alpha\": " << p.alpha << ", \"n_max_avg\": " << p.n_max_avg << ", \"delta_max\": "
    << p.delta_max << ", \"delta_min\": " << p.delta_min << "}, \"seed\": " << r.seed << ", \"plan_outcome\": \""
    << r.plan_outcome << "\", \"pt_ms\": " << r.pt_ms << ", \"planned_length_m\": " << r.planned_length
    << ", \"outcome\": \"" << r.outcome << "\", \"failure_reason\": \"" << json_escape(r.failure_reason) << "\", \"tpl_m\": " << r.tpl
    << ", \"excess_m\": " << r.excess << ", \"excess_over_reference_m\": " << r.excess_over_reference << ", \"drive_time_s\": " << r.drive_time_s << ", \"plan_wall_ms\": "
    << r.plan_wall_ms << ", \"drive_wall_ms\": " << r.drive_wall_ms << ", \"max_cross_track_m\": " << r.max_cross_track
    << ", \"plans\": " << r.plans << ", \"driven_plan\": " << r.driven_plan << ", \"dry_runs_passed\": " << r.dry_runs_passed
    << ", \"dry_run_wall_ms\": " << r.dry_run_wall_ms << ", \"start_forgiven\": " << (r.start_forgiven ? "true" : "false")
    << ", \"at_capability\": " << (r.at_capability ? "true" : "false")
    << ", \"driven_cautious\": " << (r.driven_cautious ? "true" : "false") << ", \"recoveries\": " << r.recoveries;
  if (r.live_updates > 0)
    o << ", \"live\": {\"updates\": " << r.live_updates << ", \"replans\": " << r.live_replans
      << ", \"replans_driven\": " << r.live_replans_driven << ", \"map_version\": " << r.live_map_version
      << ", \"update_ms\": " << r.live_update_ms << "}";
  if (r.planned_max_ta_cost)
    o << ", \"planned_mean_ta_cost\": " << *r.planned_mean_ta_cost << ", \"planned_max_ta_cost\": " << *r.planned_max_ta_cost;
  if (r.failure.set) {
    const auto& f = r.failure;
    o << ", \"failure\": {\"x\": " << f.x << ", \"y\": " << f.y << ", \"ta_reason\": \"" << f.ta_reason
      << "\", \"roll\": " << f.roll << ", \"pitch\": " << f.pitch << ", \"roughness\": " << f.roughness
      << ", \"cross_track_m\": " << f.cross_track
      << ", \"in_corridor\": " << (f.in_corridor ? "true" : "false") << "}";
  }
  if (keep_paths) {
    o << ", \"planned\": ";
    path(r.planned);
    o << ", \"trajectory\": ";
    path(r.trajectory);
  }
  o << "}\n";
  return o.str();
}

}  // namespace muons::sim
