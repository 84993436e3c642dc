#include "proto_convert.hpp"

#include <cmath>

#include "muons/error.hpp"

namespace muons::server {
namespace {

// Each zone costs every TA evaluation a test: a bound keeps a request from stalling the server.
constexpr int kMaxKeepOutZones = 1000;

PlanEndpoint endpoint(const v1::Endpoint& e, const char* name) {
  PlanEndpoint out;
  out.x = e.x();
  out.y = e.y();
  if (e.has_z()) out.z = e.z();
  if (e.has_yaw()) out.yaw = e.yaw();
  if (!std::isfinite(out.x)) throw InputError(std::string(name) + ".x", "must be a finite number");
  if (!std::isfinite(out.y)) throw InputError(std::string(name) + ".y", "must be a finite number");
  return out;
}

// `base` with the limits `in` sets.
CapabilityLimits with_set_fields(const v1::CapabilityLimits& in, CapabilityLimits base) {
  if (in.has_roll_limit()) base.roll_limit = in.roll_limit();
  if (in.has_pitch_min()) base.pitch_min = in.pitch_min();
  if (in.has_pitch_max()) base.pitch_max = in.pitch_max();
  if (in.has_roughness_limit()) base.roughness_limit = in.roughness_limit();
  if (in.has_ground_clearance()) base.ground_clearance = in.ground_clearance();
  return base;
}

// (reason, count) pairs as ReasonCount messages, in order.
template <typename Count>
void add_reason_counts(const std::vector<std::pair<std::string, Count>>& in,
                       google::protobuf::RepeatedPtrField<v1::ReasonCount>* out) {
  for (const auto& [reason, n] : in) {
    v1::ReasonCount* r = out->Add();
    r->set_reason(reason);
    r->set_count(n);
  }
}

}  // namespace

VehicleModel to_vehicle(const v1::VehicleLimits& in, VehicleModel v) {
  if (in.has_roll_limit()) v.roll_limit = in.roll_limit();
  if (in.has_pitch_min()) v.pitch_min = in.pitch_min();
  if (in.has_pitch_max()) v.pitch_max = in.pitch_max();
  if (in.has_roughness_limit()) v.roughness_limit = in.roughness_limit();
  if (in.has_length()) v.length = in.length();
  if (in.has_width()) v.width = in.width();
  if (in.has_ground_clearance()) v.ground_clearance = in.ground_clearance();
  if (in.has_wheelbase()) v.wheelbase = in.wheelbase();
  if (in.has_track()) v.track = in.track();
  if (in.has_tyre_radius()) v.tyre_radius = in.tyre_radius();
  if (in.has_tyre_width()) v.tyre_width = in.tyre_width();
  if (in.has_tracking_margin()) v.tracking_margin = in.tracking_margin();
  if (in.has_drift_margin()) v.drift_margin = in.drift_margin();
  if (in.has_slide_per_roll()) v.slide_per_roll = in.slide_per_roll();
  if (in.has_rough_climb_base()) v.rough_climb_base = in.rough_climb_base();
  if (in.has_rough_climb_loss()) v.rough_climb_loss = in.rough_climb_loss();
  if (in.has_patch_band()) v.patch_band = in.patch_band();
  if (in.has_body_height()) v.body_height = in.body_height();
  if (in.has_ta_cost_limit()) v.ta_cost_limit = in.ta_cost_limit();
  v.validate();
  return v;
}

VehicleProfile to_profile(const v1::VehicleProfile& in) {
  VehicleProfile p;
  p.name = in.name();
  p.description = in.description();
  p.vehicle = to_vehicle(in.vehicle(), VehicleModel{});
  p.planner = find_builtin_profile(kDefaultVehicleProfile)->planner;  // unset: the measured ones
  const v1::ProfilePlanner& pl = in.planner();
  if (pl.has_partial_extensions()) p.planner.partial_extensions = pl.partial_extensions();
  if (pl.has_birrt_max_iterations()) p.planner.birrt_max_iterations = pl.birrt_max_iterations();
  if (pl.has_birrt_scale_with_map()) p.planner.birrt_scale_with_map = pl.birrt_scale_with_map();
  if (pl.has_birrt_focus_iterations()) p.planner.birrt_focus_iterations = pl.birrt_focus_iterations();
  if (pl.has_refine_evaluations()) p.planner.refine_evaluations = pl.refine_evaluations();
  if (pl.has_w_turn()) p.planner.w_turn = pl.w_turn();
  if (pl.has_w_terrain()) p.planner.w_terrain = pl.w_terrain();
  if (pl.has_allow_untraversable_start()) p.planner.allow_untraversable_start = pl.allow_untraversable_start();
  if (pl.has_goal_tolerance_m()) p.planner.goal_tolerance = pl.goal_tolerance_m();
  if (in.has_capability()) {
    const v1::CapabilityLimits& c = in.capability();
    p.capability = with_set_fields(c, CapabilityLimits::of(p.vehicle));  // unset: the vehicle's own
  }
  return p;
}

void to_proto(const VehicleModel& v, v1::VehicleLimits* l) {
  l->set_roll_limit(v.roll_limit);
  l->set_pitch_min(v.pitch_min);
  l->set_pitch_max(v.pitch_max);
  l->set_roughness_limit(v.roughness_limit);
  l->set_length(v.length);
  l->set_width(v.width);
  l->set_ground_clearance(v.ground_clearance);
  l->set_wheelbase(v.wheelbase);
  l->set_track(v.track);
  l->set_tyre_radius(v.tyre_radius);
  l->set_tyre_width(v.tyre_width);
  l->set_tracking_margin(v.tracking_margin);
  l->set_drift_margin(v.drift_margin);
  l->set_slide_per_roll(v.slide_per_roll);
  l->set_rough_climb_base(v.rough_climb_base);
  l->set_rough_climb_loss(v.rough_climb_loss);
  l->set_patch_band(v.patch_band);
  l->set_body_height(v.body_height);
  l->set_ta_cost_limit(v.ta_cost_limit);
}

void to_proto(const VehicleProfile& in, bool builtin, v1::VehicleProfile* out) {
  out->set_name(in.name);
  out->set_description(in.description);
  out->set_builtin(builtin);
  to_proto(in.vehicle, out->mutable_vehicle());
  v1::ProfilePlanner* pl = out->mutable_planner();
  pl->set_partial_extensions(in.planner.partial_extensions);
  pl->set_birrt_max_iterations(in.planner.birrt_max_iterations);
  pl->set_birrt_scale_with_map(in.planner.birrt_scale_with_map);
  pl->set_birrt_focus_iterations(in.planner.birrt_focus_iterations);
  pl->set_refine_evaluations(in.planner.refine_evaluations);
  pl->set_w_turn(in.planner.w_turn);
  pl->set_w_terrain(in.planner.w_terrain);
  pl->set_allow_untraversable_start(in.planner.allow_untraversable_start);
  pl->set_goal_tolerance_m(in.planner.goal_tolerance);
  if (in.capability) {
    v1::CapabilityLimits* c = out->mutable_capability();
    c->set_roll_limit(in.capability->roll_limit);
    c->set_pitch_min(in.capability->pitch_min);
    c->set_pitch_max(in.capability->pitch_max);
    c->set_roughness_limit(in.capability->roughness_limit);
    c->set_ground_clearance(in.capability->ground_clearance);
  }
}

PlanRequest to_plan_request(const v1::PlanRequest& in, const VehicleProfile& profile) {
  PlanRequest r;
  profile.apply_to(r);
  if (!in.has_start()) throw InputError("start", "is required");
  if (!in.has_goal()) throw InputError("goal", "is required");
  r.start = endpoint(in.start(), "start");
  r.goal = endpoint(in.goal(), "goal");
  switch (in.parameters_case()) {
    case v1::PlanRequest::kPreset: {
      auto p = find_parameter_set(in.preset());
      if (!p) throw InputError("preset", "unknown parameter set '" + in.preset() + "' (PS1..PS20 or DoPC)");
      r.params = *p;
      break;
    }
    case v1::PlanRequest::kValues: {
      const auto& v = in.values();
      r.params = {v.r_exp_birrt(), v.k(), v.r_exp_rrtstar(), v.alpha(), v.n_max_avg(), v.delta_max(), v.delta_min()};
      try {
        r.params.validate();
      } catch (const InputError& e) {
        throw InputError("values." + e.field(), std::string(e.what()).substr(e.field().size() + 2));
      }
      break;
    }
    default: r.params = *find_parameter_set(kDefaultParameterSet);  // neither given: the paper's best
  }
  r.vehicle = to_vehicle(in.vehicle(), profile.vehicle);
  if (r.capability) {  // a limit the request sets holds in both searches
    const v1::VehicleLimits& v = in.vehicle();
    for (const auto& [set, field] : {std::pair{v.has_roll_limit(), &VehicleModel::roll_limit},
                                     std::pair{v.has_pitch_min(), &VehicleModel::pitch_min},
                                     std::pair{v.has_pitch_max(), &VehicleModel::pitch_max},
                                     std::pair{v.has_roughness_limit(), &VehicleModel::roughness_limit},
                                     std::pair{v.has_ground_clearance(), &VehicleModel::ground_clearance}})
      if (set) r.capability->hold(field, r.vehicle);
  }
  if (in.has_capability()) {  // the request's own capability limits
    r.capability = with_set_fields(in.capability(), r.capability.value_or(CapabilityLimits::of(r.vehicle)));
  }
  if (in.has_search_at_capability()) {
    if (in.search_at_capability() && !r.capability)
      throw InputError("search_at_capability", "the profile '" + profile.name + "' gives no capability to search at (set capability)");
    if (!in.search_at_capability()) r.capability.reset();
  }
  r.seed = in.seed();
  PlanOptions::validate_time_budget(in.time_budget_s(), "time_budget_s");
  r.options.time_budget_s = in.time_budget_s();
  r.options.check_edges = !in.paper_mode();
  // Set fields override the profile's planner settings.
  if (in.has_goal_tolerance_m()) {
    if (!std::isfinite(in.goal_tolerance_m()) || in.goal_tolerance_m() < 0)
      throw InputError("goal_tolerance_m", "must be a finite number >= 0 (m)");
    r.goal_tolerance = in.goal_tolerance_m();
  }
  if (in.has_allow_untraversable_start()) r.allow_untraversable_start = in.allow_untraversable_start();
  if (in.has_partial_extensions()) r.options.partial_extensions = in.partial_extensions();
  if (in.has_birrt_scale_with_map()) r.options.birrt_scale_with_map = in.birrt_scale_with_map();
  PlanOptions::validate_refine_time(in.refine_time_s(), "refine_time_s");
  r.options.refine_time_s = in.refine_time_s();
  if (in.has_refine_evaluations()) {
    PlanOptions::validate_refine_evaluations(in.refine_evaluations(), "refine_evaluations");
    r.options.refine_evaluations = in.refine_evaluations();
  }
  if (in.has_w_turn()) {
    PlanOptions::validate_turn_weight(in.w_turn(), "w_turn");
    r.options.w_turn = in.w_turn();
  }
  if (in.has_w_terrain()) {
    PlanOptions::validate_terrain_weight(in.w_terrain(), "w_terrain");
    r.options.w_terrain = in.w_terrain();
  }
  if (in.birrt_max_iterations() < 0 || in.birrt_max_iterations() > PlanOptions::kMaxBirrtIterations)
    throw InputError("birrt_max_iterations", "must be in [0, " + std::to_string(PlanOptions::kMaxBirrtIterations) +
                                                 "] (0: the vehicle profile's)");
  if (in.birrt_max_iterations() > 0) r.options.birrt_max_iterations = in.birrt_max_iterations();
  if (in.has_birrt_focus_iterations()) {
    PlanOptions::validate_focus_iterations(in.birrt_focus_iterations(), "birrt_focus_iterations");
    r.options.birrt_focus_iterations = in.birrt_focus_iterations();
  }
  if (in.keep_out_size() > kMaxKeepOutZones)
    throw InputError("keep_out", "at most " + std::to_string(kMaxKeepOutZones) + " zones, got " + std::to_string(in.keep_out_size()));
  for (const v1::KeepOutZone& z : in.keep_out()) r.keep_out.push_back({z.x(), z.y(), z.radius()});
  validate_keep_out(r.keep_out, r.start.x, r.start.y, r.goal.x, r.goal.y);  // before the plan is queued
  return r;
}

CloudFormat to_cloud_format(v1::MapFormat f) {
  switch (f) {
    case v1::MAP_FORMAT_PCD: return CloudFormat::Pcd;
    case v1::MAP_FORMAT_PLY: return CloudFormat::Ply;
    case v1::MAP_FORMAT_XYZ: return CloudFormat::RawXyz;
    case v1::MAP_FORMAT_LAS: return CloudFormat::Las;
    case v1::MAP_FORMAT_GEOTIFF: return CloudFormat::GeoTiff;
    default: return CloudFormat::Auto;
  }
}

EditRegion to_edit_region(const v1::MapRegion& in, const std::string& field) {
  EditRegion r;
  const bool box = in.min_x() != 0 || in.min_y() != 0 || in.max_x() != 0 || in.max_y() != 0;
  if (in.polygon_size() > 0) {
    if (box) throw InputError(field, "give a box (min_x .. max_y) or a polygon, not both");
    for (const v1::XY& v : in.polygon()) r.polygon.emplace_back(v.x(), v.y());
  } else {
    if (!box) throw InputError(field, "has neither a box nor a polygon");
    if (!(in.min_x() < in.max_x()) || !(in.min_y() < in.max_y()))
      throw InputError(field, "the box needs min_x < max_x and min_y < max_y (it has no area otherwise)");
    r.polygon = {{in.min_x(), in.min_y()}, {in.max_x(), in.min_y()}, {in.max_x(), in.max_y()}, {in.min_x(), in.max_y()}};
  }
  if (in.has_z_min()) r.z_min = in.z_min();
  if (in.has_z_max()) r.z_max = in.z_max();
  MapEdit one;
  one.remove.push_back(r);
  try {
    validate_edit(one);
  } catch (const InputError& e) {  // "remove[0].polygon" -> field + ".polygon"
    const std::string& f = e.field();
    throw InputError(field + f.substr(std::min(f.size(), f.find('.'))), e.problem());
  }
  return r;
}

v1::MapFormat to_map_format(CloudFormat f) {
  switch (f) {
    case CloudFormat::Pcd: return v1::MAP_FORMAT_PCD;
    case CloudFormat::Ply: return v1::MAP_FORMAT_PLY;
    case CloudFormat::RawXyz: return v1::MAP_FORMAT_XYZ;
    case CloudFormat::Las: return v1::MAP_FORMAT_LAS;
    case CloudFormat::GeoTiff: return v1::MAP_FORMAT_GEOTIFF;
    default: return v1::MAP_FORMAT_UNSPECIFIED;
  }
}

v1::PlanOutcome to_proto(PlanOutcome o) {
  switch (o) {
    case PlanOutcome::Success: return v1::PLAN_OUTCOME_SUCCESS;
    case PlanOutcome::StartOffMap: return v1::PLAN_OUTCOME_START_OFF_MAP;
    case PlanOutcome::GoalOffMap: return v1::PLAN_OUTCOME_GOAL_OFF_MAP;
    case PlanOutcome::StartUntraversable: return v1::PLAN_OUTCOME_START_UNTRAVERSABLE;
    case PlanOutcome::GoalUntraversable: return v1::PLAN_OUTCOME_GOAL_UNTRAVERSABLE;
    case PlanOutcome::NoPath: return v1::PLAN_OUTCOME_NO_PATH;
    case PlanOutcome::TimedOut: return v1::PLAN_OUTCOME_TIMED_OUT;
    case PlanOutcome::Cancelled: return v1::PLAN_OUTCOME_CANCELLED;
  }
  return v1::PLAN_OUTCOME_UNSPECIFIED;
}

void to_proto(const Pose& in, v1::Pose* out) {
  out->set_x(in.x);
  out->set_y(in.y);
  out->set_z(in.z);
  out->set_roll(in.roll);
  out->set_pitch(in.pitch);
  out->set_yaw(in.yaw);
}

void to_proto(const PhaseStats& in, v1::PhaseStats* out) {
  out->set_name(in.name);
  out->set_time_ms(in.time_ms);
  out->set_iterations(in.iterations);
  out->set_vertices(in.vertices);
  out->set_path_length_m(in.path_length);
  out->set_ta_evaluations(in.ta_evaluations);
  out->set_exit(in.exit);
}

void to_proto(const PathImprovement& in, v1::PathImprovement* out) {
  out->set_phase(in.phase);
  out->set_path_length_m(in.path_length);
  out->set_time_ms(in.time_ms);
  for (const Pose& p : in.waypoints) to_proto(p, out->add_waypoints());
}

void to_proto(const PlannerParameters& p, v1::PlannerParameters* out) {
  out->set_r_exp_birrt(p.r_exp_birrt);
  out->set_k(p.k);
  out->set_r_exp_rrtstar(p.r_exp_rrtstar);
  out->set_alpha(p.alpha);
  out->set_n_max_avg(p.n_max_avg);
  out->set_delta_max(p.delta_max);
  out->set_delta_min(p.delta_min);
}

void to_proto(const PlanResult& in, const PlanRequest& request, const std::string& map_id, v1::PlanResponse* out) {
  out->set_outcome(to_proto(in.outcome));
  out->set_message(in.message);
  for (const Pose& p : in.waypoints) to_proto(p, out->add_waypoints());
  for (const PhaseStats& s : in.phases) to_proto(s, out->add_phases());
  out->set_path_length_m(in.path_length);
  out->set_planning_time_ms(in.time_ms);
  out->set_ta_evaluations(in.ta_evaluations);
  to_proto(request.params, out->mutable_parameters());
  out->set_map_id(map_id);
  if (in.start_assessment) to_proto(*in.start_assessment, out->mutable_start_assessment());
  if (in.goal_assessment) to_proto(*in.goal_assessment, out->mutable_goal_assessment());
  if (in.goal_substitute) to_proto(*in.goal_substitute, out->mutable_goal_substitute());
  out->set_start_forgiven(in.start_forgiven);
  if (in.nearest_passing) to_proto(*in.nearest_passing, out->mutable_nearest_passing());
  to_proto(in.at_capability ? request.capability->applied_to(request.vehicle) : request.vehicle, out->mutable_vehicle());
  out->set_at_capability(in.at_capability);
  if (in.path_terrain) {
    const PathTerrain& t = *in.path_terrain;
    auto* o = out->mutable_path_terrain();
    o->set_samples(t.samples);
    o->set_failing_edges(t.failing_edges);
    o->set_mean_ta_cost(t.mean_ta_cost);
    o->set_max_ta_cost(t.max_ta_cost);
    to_proto(t.hardest, o->mutable_hardest());
    add_reason_counts(t.failing_by, o->mutable_failing_by());
    o->set_failing_beside(t.failing_beside);
  }
  if (in.frontier) {
    const SearchFrontier& f = *in.frontier;
    auto* o = out->mutable_frontier();
    to_proto(f.nearest_to_goal, o->mutable_nearest_to_goal());
    o->set_distance_to_goal_m(f.distance_to_goal);
    to_proto(f.nearest_to_start, o->mutable_nearest_to_start());
    o->set_distance_to_start_m(f.distance_to_start);
    o->set_gap_m(f.gap);
    to_proto(f.gap_start, o->mutable_gap_start());
    to_proto(f.gap_goal, o->mutable_gap_goal());
    o->set_start_tree_vertices(f.start_tree_vertices);
    o->set_goal_tree_vertices(f.goal_tree_vertices);
    add_reason_counts(f.blocked_by, o->mutable_blocked_by());
  }
}

void to_proto(const Assessment& in, v1::TerrainAssessment* out) {
  out->set_traversable(in.traversable);
  out->set_reason(ta_reason_name(in.reason));
  to_proto(in.pose, out->mutable_pose());
  out->set_roughness(in.roughness);
  out->set_points(in.points);
}

void to_proto(const MapRecord& in, v1::MapInfo* out) {
  out->set_id(in.id);
  out->set_name(in.name);
  out->set_frame(in.frame);
  out->set_format(to_map_format(in.format));
  out->set_point_count(in.points);
  auto* b = out->mutable_bounds();
  b->set_min_x(in.bounds.min.x());
  b->set_min_y(in.bounds.min.y());
  b->set_min_z(in.bounds.min.z());
  b->set_max_x(in.bounds.max.x());
  b->set_max_y(in.bounds.max.y());
  b->set_max_z(in.bounds.max.z());
  out->set_spacing_m(in.spacing);
  out->set_byte_size(in.upload_bytes);
  out->set_ingest_ms(in.ingest_ms);
  out->mutable_created()->set_seconds(in.created_unix_ms / 1000);
  out->mutable_created()->set_nanos(static_cast<int32_t>((in.created_unix_ms % 1000) * 1000000));
  out->set_non_finite_removed(in.non_finite_removed);
  out->set_not_ground_removed(in.not_ground_removed);
  out->set_outliers_removed(in.outliers_removed);
  out->set_loaded(in.loaded);
  out->set_units(in.units);
  out->set_xy_unit_m(in.xy_unit_m);
  out->set_z_unit_m(in.z_unit_m);
  out->set_crs(in.crs);
  out->set_version(in.version);
  out->mutable_updated()->set_seconds(in.updated_unix_ms / 1000);
  out->mutable_updated()->set_nanos(static_cast<int32_t>((in.updated_unix_ms % 1000) * 1000000));
  out->set_oldest_version(in.oldest_version);
}

int assess_poses(const std::shared_ptr<const TerrainMap>& map, const v1::AssessTerrainRequest& in,
                 const VehicleProfile& profile, v1::AssessTerrainResponse* out) {
  const TerrainAssessor ta(map, to_vehicle(in.vehicle(), profile.vehicle));
  int passed = 0;
  for (int i = 0; i < in.poses_size(); ++i) {
    const auto& p = in.poses(i);
    const std::string field = "poses[" + std::to_string(i) + "]";
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !std::isfinite(p.yaw()))
      throw InputError(field, "x, y and yaw must be finite numbers");
    if (p.has_z_from() && !std::isfinite(p.z_from())) throw InputError(field + ".z_from", "must be a finite number");
    // Poses are in the map file's frame, TA in the map's (TerrainMap::origin).
    const Eigen::Vector3d& o = map->origin();
    Assessment a = ta.assess(p.x() - o.x(), p.y() - o.y(), p.yaw(),
                             p.has_z_from() ? std::optional<double>(p.z_from() - o.z()) : std::nullopt);
    a.pose.x += o.x();
    a.pose.y += o.y();
    a.pose.z += o.z();
    passed += a.traversable;
    to_proto(a, out->add_assessments());
  }
  return passed;
}

RegionSpec to_region_spec(const v1::AssessRegionRequest& in, const TerrainMap& map) {
  const Eigen::Vector3d& o = map.origin();
  RegionSpec s;
  if (in.min_x() == 0 && in.min_y() == 0 && in.max_x() == 0 && in.max_y() == 0) {  // the whole map
    const Bounds& b = map.bounds();
    s.min_x = b.min.x(), s.min_y = b.min.y(), s.max_x = b.max.x(), s.max_y = b.max.y();
  } else {  // the request is in the file's frame
    s.min_x = in.min_x() - o.x(), s.min_y = in.min_y() - o.y(), s.max_x = in.max_x() - o.x(), s.max_y = in.max_y() - o.y();
  }
  s.resolution = in.resolution() == 0 ? 0.5 : in.resolution();
  if (in.headings_size() > 0 && in.worst_over_headings() > 0)
    throw InputError("worst_over_headings", "give headings or worst_over_headings, not both");
  if (in.headings_size() > 0) {
    s.headings.assign(in.headings().begin(), in.headings().end());
  } else {
    const uint32_t n = in.worst_over_headings() == 0 ? 8 : in.worst_over_headings();
    if (n > static_cast<uint32_t>(kMaxRegionHeadings))
      throw InputError("worst_over_headings", std::to_string(n) + " headings: give 1 to " + std::to_string(kMaxRegionHeadings));
    s.headings = evenly_spaced_headings(static_cast<int>(n), "worst_over_headings");
    s.worst = true;
  }
  if (in.has_z_from()) s.z_from = in.z_from() - o.z();
  validate_region(s);
  return s;
}

void to_proto(const RegionSpec& spec, const Eigen::Vector3d& origin, v1::RegionGrid* out) {
  const RegionGrid g = region_grid(spec);
  out->set_min_x(g.min_x + origin.x());
  out->set_max_y(g.max_y + origin.y());
  out->set_resolution(g.resolution);
  out->set_columns(static_cast<uint32_t>(g.columns));
  out->set_rows(static_cast<uint32_t>(g.rows));
  for (double h : spec.headings) out->add_headings(h);
  out->set_worst(spec.worst);
  out->set_layers(spec.worst ? 1u : static_cast<uint32_t>(spec.headings.size()));
}

void to_proto(const RegionCell& in, double origin_z, v1::RegionCell* out) {
  out->set_verdict(in.verdict);
  out->set_roll(in.roll);
  out->set_pitch(in.pitch);
  out->set_roughness(in.roughness);
  out->set_points(static_cast<uint32_t>(std::max(0, in.points)));
  if (std::isfinite(in.level)) out->set_level(static_cast<float>(in.level + origin_z));
}

}  // namespace muons::server
