#include "planning_service.hpp"

#include <chrono>
#include <cmath>
#include <map>

#include "muons/error.hpp"
#include "durable_file.hpp"
#include "proto_convert.hpp"
#include "service_errors.hpp"

namespace muons::server {
namespace {

// Declared before a request's map, so that it runs once the request has let go of it: the
// store then holds its maps back within --max-loaded-points (the tiles its casts built count).
class WithinLimitAfter {
 public:
  WithinLimitAfter(MapStore& store, Metrics& metrics) : store_(store), metrics_(metrics) {}
  ~WithinLimitAfter() {
    try {
      metrics_.set_points_held(store_.keep_within_limit());
    } catch (...) {  // memory comes back on the next request
    }
  }
  WithinLimitAfter(const WithinLimitAfter&) = delete;
  WithinLimitAfter& operator=(const WithinLimitAfter&) = delete;

 private:
  MapStore& store_;
  Metrics& metrics_;
};

using Clock = std::chrono::steady_clock;
constexpr std::size_t kMaxChunk = 1 << 20;
constexpr int kMaxPoses = 100000;
constexpr int kRegionCellsPerMessage = 8192;  // about 200 kB: well under gRPC's 4 MB message limit

const char* code_name(grpc::StatusCode c) {
  static const char* names[] = {"OK", "CANCELLED", "UNKNOWN", "INVALID_ARGUMENT", "DEADLINE_EXCEEDED", "NOT_FOUND",
                                "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
                                "ABORTED", "OUT_OF_RANGE", "UNIMPLEMENTED", "INTERNAL", "UNAVAILABLE", "DATA_LOSS",
                                "UNAUTHENTICATED"};
  const int i = static_cast<int>(c);
  return i >= 0 && i <= 16 ? names[i] : "UNKNOWN";
}

// The RPC deadline on the steady clock; nullopt when the client set none.
std::optional<Clock::time_point> rpc_deadline(const grpc::ServerContext* ctx) {
  const auto left = ctx->deadline() - std::chrono::system_clock::now();
  if (left > std::chrono::hours(24 * 365)) return std::nullopt;
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(left);
}

}  // namespace

PlanningService::PlanningService(MapStore& store, ProfileStore& profiles, PlanPool& pool, Metrics& metrics,
                                 RequestLog& log, std::string token)
    : store_(store), profiles_(profiles), pool_(pool), metrics_(metrics), log_(log), token_(std::move(token)) {
  update_map_gauges();
}

grpc::Status PlanningService::check_auth(grpc::ServerContext* ctx) const {
  if (token_.empty()) return grpc::Status::OK;
  const auto& md = ctx->client_metadata();
  auto it = md.find("authorization");
  if (it == md.end()) return {grpc::StatusCode::UNAUTHENTICATED, "missing bearer token (authorization metadata)"};
  const std::string got(it->second.data(), it->second.size()), want = "Bearer " + token_;
  unsigned diff = got.size() != want.size();
  for (std::size_t i = 0; i < std::min(got.size(), want.size()); ++i) diff |= got[i] ^ want[i];  // constant time
  if (diff) return {grpc::StatusCode::UNAUTHENTICATED, "wrong bearer token"};
  return grpc::Status::OK;
}

void PlanningService::update_map_gauges() {
  metrics_.set_maps(store_.stored_count(), store_.loaded_count(), store_.stored_bytes(), store_.tile_bytes());
  metrics_.set_points_held(store_.points_held());
  update_load_gauges();
}

void PlanningService::update_load_gauges() {  // two counters: cheap enough for every request
  metrics_.set_map_loads(store_.loads_opened(), store_.loads_ingested());
}

template <class Body>
grpc::Status PlanningService::handle(const char* method, grpc::ServerContext* ctx, Body&& body) {
  const auto t0 = Clock::now();
  Call call;
  grpc::Status st = check_auth(ctx);
  if (st.ok()) {
    try {
      st = body(call);
    } catch (const InputError& e) {
      st = {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
    } catch (const NotFoundError& e) {
      st = {grpc::StatusCode::NOT_FOUND, e.what()};
    } catch (const LimitError& e) {
      st = {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
    } catch (const ConflictError& e) {
      st = {grpc::StatusCode::ABORTED, e.what()};
    } catch (const DamagedError& e) {
      st = {grpc::StatusCode::DATA_LOSS, e.what()};
      log_.error(e.what());
    } catch (const std::exception& e) {
      st = {grpc::StatusCode::INTERNAL, std::string("internal error: ") + e.what()};
      log_.error(std::string(method) + ": " + e.what());
    }
  }
  const char* code = code_name(st.error_code());
  metrics_.count_request(method, code);
  if (!st.ok() && call.outcome.empty()) call.outcome = st.error_message();
  log_.request(method, call.map, call.outcome, code,
               std::chrono::duration<double, std::milli>(Clock::now() - t0).count(), ctx->peer());
  return st;
}

grpc::Status PlanningService::UploadMap(grpc::ServerContext* ctx, grpc::ServerReader<v1::UploadMapRequest>* reader,
                                        v1::MapInfo* response) {
  return handle("UploadMap", ctx, [&](Call& call) -> grpc::Status {
    v1::UploadMapRequest msg;
    if (!reader->Read(&msg) || !msg.has_header())
      throw InputError("header", "the first message of an upload must be the header");
    UploadHeader h{msg.header().name(), msg.header().frame(), to_cloud_format(msg.header().format()),
                   msg.header().drop_non_finite(), msg.header().ground_only(), msg.header().keep_outliers(),
                   msg.header().units()};
    call.map = h.name;
    auto upload = store_.begin_upload(h);
    while (reader->Read(&msg)) {
      if (msg.has_header()) throw InputError("header", "sent twice; only the first message is a header");
      if (msg.chunk().size() > kMaxChunk)
        throw InputError("chunk", std::to_string(msg.chunk().size()) + " bytes, more than 1 MiB");
      upload->write(msg.chunk());
      if (ctx->IsCancelled()) break;
    }
    if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "upload interrupted; nothing was stored"};
    if (upload->bytes() == 0) throw InputError("chunk", "no data: the map is empty");
    const MapRecord r = upload->commit();
    to_proto(r, response);
    call.map = r.id;
    call.outcome = "stored " + std::to_string(r.points) + " points";
    update_map_gauges();
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::ListMaps(grpc::ServerContext* ctx, const v1::ListMapsRequest*,
                                       v1::ListMapsResponse* response) {
  return handle("ListMaps", ctx, [&](Call& call) -> grpc::Status {
    for (const MapRecord& r : store_.list()) to_proto(r, response->add_maps());
    call.outcome = std::to_string(response->maps_size()) + " maps";
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::GetMap(grpc::ServerContext* ctx, const v1::GetMapRequest* request, v1::MapInfo* response) {
  return handle("GetMap", ctx, [&](Call& call) -> grpc::Status {
    call.map = request->map();
    to_proto(store_.find(request->map()), response);
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::DeleteMap(grpc::ServerContext* ctx, const v1::DeleteMapRequest* request,
                                        v1::DeleteMapResponse* response) {
  return handle("DeleteMap", ctx, [&](Call& call) -> grpc::Status {
    call.map = request->map();
    if (request->versions_before() > 0) {
      const MapRecord r = store_.drop_versions_before(request->map(), request->versions_before());
      response->set_id(r.id);
      to_proto(r, response->mutable_map());
      call.outcome = "versions before " + std::to_string(request->versions_before()) + " deleted";
      return grpc::Status::OK;
    }
    response->set_id(store_.remove(request->map()));
    call.outcome = "deleted";
    update_map_gauges();
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::UpdateMap(grpc::ServerContext* ctx, grpc::ServerReader<v1::UpdateMapRequest>* reader,
                                        v1::UpdateMapResponse* response) {
  return handle("UpdateMap", ctx, [&](Call& call) -> grpc::Status {
    v1::UpdateMapRequest msg;
    if (!reader->Read(&msg) || !msg.has_header())
      throw InputError("header", "the first message of an update must be the header");
    const v1::MapUpdateHeader h = msg.header();
    call.map = h.map();
    if (h.map().empty()) throw InputError("header.map", "is required (a map id or name)");
    // The regions, checked before any byte of the scan is read.
    std::vector<EditRegion> regions;
    for (int i = 0; i < h.remove_size(); ++i) regions.push_back(to_edit_region(h.remove(i), "header.remove[" + std::to_string(i) + "]"));
    if (h.has_sensor_origin() && h.add_format() == v1::MAP_FORMAT_UNSPECIFIED)
      throw InputError("header.sensor_origin", "given without a scan (add_format and chunks) whose beams it would clear along");
    // The scan, to a temporary file of the store's (gone when this call ends).
    std::optional<LoadedCloud> scan;
    if (h.add_format() != v1::MAP_FORMAT_UNSPECIFIED) {
      const CloudFormat format = to_cloud_format(h.add_format());
      if (format == CloudFormat::Auto || format == CloudFormat::GeoTiff)
        throw InputError("header.add_format", "a scan is PCD, PLY, XYZ or LAS");
      TempFile file(store_.temp_path("update-" + std::to_string(next_temp_++) + "." + cloud_format_name(format)));
      uint64_t bytes = 0;
      while (reader->Read(&msg)) {
        if (msg.has_header()) throw InputError("header", "sent twice; only the first message is a header");
        if (msg.chunk().size() > kMaxChunk)
          throw InputError("chunk", std::to_string(msg.chunk().size()) + " bytes, more than 1 MiB");
        bytes += msg.chunk().size();
        if (bytes > store_.limits().max_upload_bytes)
          throw LimitError("the scan is larger than the server's limit of " +
                           std::to_string(store_.limits().max_upload_bytes) + " bytes");
        file.write(msg.chunk());
        if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "update interrupted; nothing was changed"};
      }
      if (bytes == 0) throw InputError("chunk", "add_format is set but no scan followed");
      file.close();
      LoadOptions lo;
      lo.format = format;
      lo.non_finite = h.drop_non_finite() ? NonFinitePolicy::Remove : NonFinitePolicy::Reject;
      lo.units = h.units();
      try {
        scan = load_point_cloud(file.path(), lo);
      } catch (const InputError& e) {
        throw InputError("add", e.problem());
      }
    } else if (reader->Read(&msg)) {
      throw InputError("header.add_format", msg.has_header() ? "the header was sent twice"
                                                            : "chunks were sent but add_format names no format for them");
    }
    if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "update interrupted; nothing was changed"};
    UpdateReport report;
    // In the map's local coordinates, which only the store knows (its origin).
    const auto make_edit = [&](const MapRecord& map) {
      MapEdit e;
      const Eigen::Vector3d& o = map.origin;
      for (EditRegion r : regions) {
        for (Eigen::Vector2d& v : r.polygon) v -= o.head<2>();
        if (r.z_min) *r.z_min -= o.z();
        if (r.z_max) *r.z_max -= o.z();
        e.remove.push_back(std::move(r));
      }
      if (scan) {
        const Eigen::Vector3d shift = scan->origin - o;
        e.add.reserve(scan->points.size());
        for (const Point& p : scan->points) e.add.push_back((p.cast<double>() + shift).cast<float>());
      }
      if (h.has_sensor_origin())
        e.sensor_origin = Eigen::Vector3d(h.sensor_origin().x(), h.sensor_origin().y(), h.sensor_origin().z()) - o;
      try {
        validate_edit(e);
      } catch (const InputError& err) {
        throw err.within(err.field() == "update" ? "" : "header.");
      }
      return e;
    };
    const MapRecord r = store_.update(h.map(), h.expected_version(), make_edit, &report);
    to_proto(r, response->mutable_map());
    response->set_removed_in_regions(report.edit.removed_in_regions);
    response->set_cleared_by_beams(report.edit.cleared_by_beams);
    response->set_added(report.edit.added);
    response->set_ingest_ms(report.ingest_ms);
    response->set_incremental(report.incremental);
    response->set_rebuilt_whole_because(report.rebuilt_whole_because);
    response->set_recomputed_points(report.recomputed_points);
    response->set_surface_tiles_built(report.surface_tiles_built);
    call.map = r.id;
    call.outcome = "version " + std::to_string(r.version) + ": " + std::to_string(report.edit.removed_in_regions) +
                   " removed, " + std::to_string(report.edit.cleared_by_beams) + " cleared, " +
                   std::to_string(report.edit.added) + " added, " +
                   (report.incremental ? std::to_string(report.recomputed_points) + " points redone"
                                       : "built whole (" + report.rebuilt_whole_because + ")") +
                   " in " + std::to_string(static_cast<int64_t>(report.ingest_ms)) + " ms";
    update_map_gauges();
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::admit(grpc::ServerContext* ctx, std::optional<Clock::time_point> deadline,
                                    std::optional<PlanPool::Ticket>& ticket) {
  if (auto t = pool_.try_enter()) ticket.emplace(std::move(*t));
  else
    return {grpc::StatusCode::RESOURCE_EXHAUSTED,
            "planning pool full: " + std::to_string(pool_.workers()) + " plans running and " +
                std::to_string(pool_.queue_capacity()) + " queued; retry later"};
  if (const auto wait = ticket->expected_wait(); wait && deadline && Clock::now() + *wait > *deadline) {
    const auto ms = [](auto d) { return std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(d).count()); };
    return {grpc::StatusCode::DEADLINE_EXCEEDED, "the deadline (in " + ms(*deadline - Clock::now()) +
                                                     " ms) would pass before a worker is free (about " + ms(*wait) +
                                                     " ms at recent plan times): not queued"};
  }
  const auto gone = [&] {
    return shutting_down_.load() || ctx->IsCancelled() || (deadline && Clock::now() >= *deadline);
  };
  if (!ticket->run_when_ready(gone)) {
    if (shutting_down_) return {grpc::StatusCode::UNAVAILABLE, "server shutting down"};
    if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "cancelled while queued"};
    return {grpc::StatusCode::DEADLINE_EXCEEDED, "deadline passed while queued for a worker"};
  }
  metrics_.observe_queue_wait(ticket->waited_s());
  return grpc::Status::OK;
}

grpc::Status PlanningService::run_plan(grpc::ServerContext* ctx, const v1::PlanRequest& in, v1::PlanResponse* out,
                                       const PlanControl& listeners, Call& call) {
  call.map = in.map();
  const PlanRequest req = to_plan_request(in, profiles_.find(in.vehicle_profile(), "vehicle_profile"));
  std::string map_id;
  uint64_t map_version = 0;
  const WithinLimitAfter within(store_, metrics_);
  auto map = store_.load(in.map(), &map_id, &map_version);
  update_load_gauges();  // a load may have opened or ingested a map
  call.map = map_id;
  std::optional<PlanPool::Ticket> ticket;
  const auto deadline = rpc_deadline(ctx);
  if (grpc::Status st = admit(ctx, deadline, ticket); !st.ok()) return st;
  PlanControl control = listeners;
  control.is_cancelled = [&] { return shutting_down_.load() || ctx->IsCancelled(); };
  control.deadline = deadline;
  const PlanResult res = plan(map, req, control);
  metrics_.observe_plan(plan_outcome_name(res.outcome), res.time_ms / 1000.0);
  to_proto(res, req, map_id, out);
  out->set_map_version(map_version);
  call.outcome = plan_outcome_name(res.outcome);
  if (res.outcome == PlanOutcome::Cancelled && ctx->IsCancelled())
    return {grpc::StatusCode::CANCELLED, "cancelled by the client"};
  return grpc::Status::OK;
}

grpc::Status PlanningService::Plan(grpc::ServerContext* ctx, const v1::PlanRequest* request,
                                   v1::PlanResponse* response) {
  return handle("Plan", ctx, [&](Call& call) { return run_plan(ctx, *request, response, PlanControl{}, call); });
}

grpc::Status PlanningService::PlanStream(grpc::ServerContext* ctx, const v1::PlanRequest* request,
                                         grpc::ServerWriter<v1::PlanEvent>* writer) {
  return handle("PlanStream", ctx, [&](Call& call) -> grpc::Status {
    v1::PlanEvent result;
    PlanControl listeners;
    listeners.on_progress = [&](const PlanProgress& p) {
      v1::PlanEvent e;
      auto* pr = e.mutable_progress();
      pr->set_phase(p.phase);
      pr->set_done(p.done);
      if (p.done) to_proto(p.stats, pr->mutable_stats());
      writer->Write(e);
    };
    listeners.on_improvement = [&](const PathImprovement& i) {
      v1::PlanEvent e;
      to_proto(i, e.mutable_improvement());
      writer->Write(e);
    };
    grpc::Status st = run_plan(ctx, *request, result.mutable_result(), listeners, call);
    if (st.ok()) writer->Write(result);
    return st;
  });
}

grpc::Status PlanningService::AssessTerrain(grpc::ServerContext* ctx, const v1::AssessTerrainRequest* request,
                                            v1::AssessTerrainResponse* response) {
  return handle("AssessTerrain", ctx, [&](Call& call) -> grpc::Status {
    call.map = request->map();
    std::string map_id;
    if (request->poses_size() > kMaxPoses)
      throw InputError("poses", std::to_string(request->poses_size()) + " poses, more than " +
                                    std::to_string(kMaxPoses) + " per request");
    const WithinLimitAfter within(store_, metrics_);
    auto map = store_.load(request->map(), &map_id);
    update_load_gauges();  // a load may have opened or ingested a map
    call.map = map_id;
    const int passed =
        assess_poses(map, *request, profiles_.find(request->vehicle_profile(), "vehicle_profile"), response);
    call.outcome = std::to_string(passed) + " of " + std::to_string(request->poses_size()) + " traversable";
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::AssessRegion(grpc::ServerContext* ctx, const v1::AssessRegionRequest* request,
                                           grpc::ServerWriter<v1::AssessRegionResponse>* writer) {
  return handle("AssessRegion", ctx, [&](Call& call) -> grpc::Status {
    call.map = request->map();
    const VehicleProfile& profile = profiles_.find(request->vehicle_profile(), "vehicle_profile");
    std::string map_id;
    uint64_t version = 0;
    const WithinLimitAfter within(store_, metrics_);
    auto map = store_.load(request->map(), &map_id, &version);
    update_load_gauges();  // a load may have opened or ingested a map
    call.map = map_id;
    const MapRecord record = store_.find(map_id + "@" + std::to_string(version));  // its CRS and units
    const RegionSpec spec = to_region_spec(*request, *map);
    const TerrainAssessor ta(map, to_vehicle(request->vehicle(), profile.vehicle));
    const auto queued = Clock::now();
    std::optional<PlanPool::Ticket> ticket;
    const auto deadline = rpc_deadline(ctx);
    if (grpc::Status st = admit(ctx, deadline, ticket); !st.ok()) return st;
    const auto t0 = Clock::now();
    const Eigen::Vector3d& o = map->origin();
    {
      v1::AssessRegionResponse first;
      v1::RegionGrid* g = first.mutable_grid();
      to_proto(spec, o, g);
      g->set_map_id(map_id);
      g->set_crs(record.crs);
      g->set_xy_unit_m(record.xy_unit_m);
      g->set_vehicle_profile(profile.name);
      writer->Write(first);
    }
    // Rows go out as they are assessed, a few thousand cells to a message.
    const int columns = region_grid(spec).columns, rows_per_message = std::max(1, kRegionCellsPerMessage / columns);
    VerdictTable verdicts;
    std::vector<v1::AssessRegionResponse> pending;  // one per layer, the rows not yet sent
    std::map<int, int64_t> counts;                   // cells per verdict index
    const auto flush = [&] {
      for (auto& m : pending) {
        if (m.rows().cells_size() == 0) continue;
        for (const std::string& v : verdicts.names()) m.mutable_rows()->add_verdicts(v);
        writer->Write(m);
        m.mutable_rows()->Clear();
      }
    };
    bool stopped = false;
    const bool done = assess_region(ta, spec, verdicts, [&](int row, const std::vector<std::vector<RegionCell>>& layers) {
      if (shutting_down_.load() || ctx->IsCancelled() || (deadline && Clock::now() >= *deadline)) {
        stopped = true;
        return false;
      }
      pending.resize(layers.size());
      for (std::size_t l = 0; l < layers.size(); ++l) {
        v1::RegionRows* r = pending[l].mutable_rows();
        if (r->cells_size() == 0) {
          r->set_layer(static_cast<uint32_t>(l));
          r->set_first_row(static_cast<uint32_t>(row));
        }
        for (const RegionCell& c : layers[l]) {
          to_proto(c, o.z(), r->add_cells());
          ++counts[c.verdict];
        }
      }
      if ((row + 1) % rows_per_message == 0) flush();
      return true;
    });
    if (!done || stopped) {
      if (shutting_down_) return {grpc::StatusCode::UNAVAILABLE, "server shutting down"};
      if (ctx->IsCancelled()) return {grpc::StatusCode::CANCELLED, "cancelled by the client"};
      return {grpc::StatusCode::DEADLINE_EXCEEDED, "the deadline passed before the region was assessed"};
    }
    flush();
    v1::AssessRegionResponse last;
    v1::RegionSummary* sum = last.mutable_summary();
    int64_t passed = 0, cells = 0;
    for (const auto& [v, n] : counts) {
      auto* rc = sum->add_cells();
      rc->set_reason(verdicts.names()[v]);
      rc->set_count(n);
      passed += v == 0 ? n : 0;
      cells += n;
    }
    sum->set_ta_evaluations(ta.evaluations());
    sum->set_time_ms(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    sum->set_queued_ms(std::chrono::duration<double, std::milli>(t0 - queued).count());
    writer->Write(last);
    call.outcome = std::to_string(passed) + " of " + std::to_string(cells) + " cells traversable";
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::ListParameterSets(grpc::ServerContext* ctx, const v1::ListParameterSetsRequest*,
                                                v1::ListParameterSetsResponse* response) {
  return handle("ListParameterSets", ctx, [&](Call&) -> grpc::Status {
    for (const auto& s : parameter_sets()) {
      auto* out = response->add_sets();
      out->set_name(s.name);
      to_proto(s.values, out->mutable_values());
      out->set_note(s.note);
    }
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::PutVehicleProfile(grpc::ServerContext* ctx, const v1::PutVehicleProfileRequest* request,
                                                v1::VehicleProfile* response) {
  return handle("PutVehicleProfile", ctx, [&](Call& call) -> grpc::Status {
    if (!request->has_profile()) throw InputError("profile", "is required");
    call.outcome = request->profile().name();
    VehicleProfile p;
    try {
      p = to_profile(request->profile());
    } catch (const InputError& e) {
      throw e.within("profile.");
    }
    profiles_.put(p);
    to_proto(p, false, response);
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::ListVehicleProfiles(grpc::ServerContext* ctx, const v1::ListVehicleProfilesRequest*,
                                                  v1::ListVehicleProfilesResponse* response) {
  return handle("ListVehicleProfiles", ctx, [&](Call&) -> grpc::Status {
    for (const KnownProfile& k : profiles_.list()) to_proto(k.profile, k.builtin, response->add_profiles());
    return grpc::Status::OK;
  });
}

grpc::Status PlanningService::DeleteVehicleProfile(grpc::ServerContext* ctx, const v1::DeleteVehicleProfileRequest* request,
                                                   v1::DeleteVehicleProfileResponse*) {
  return handle("DeleteVehicleProfile", ctx, [&](Call& call) -> grpc::Status {
    call.outcome = request->name();
    profiles_.remove(request->name());
    return grpc::Status::OK;
  });
}

}  // namespace muons::server
