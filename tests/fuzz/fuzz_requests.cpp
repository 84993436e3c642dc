// libFuzzer harness for request conversion: arbitrary bytes as a muons.v1.PlanRequest,
// VehicleProfile, AssessRegionRequest, MapUpdateHeader (its regions and sensor origin applied
// to the map's points, with a fixed scan when it adds one) or AssessTerrainRequest (the first
// byte picks which), converted and validated
// as the server does, then planned or assessed on a small fixed map (a profile: stored as
// JSON and read back). Every input must give a result or an
// InputError naming the field: anything else is a finding.
#include <chrono>
#include <cstdint>

#include "muons/error.hpp"
#include "muons/map_edit.hpp"
#include "muons/planner.hpp"
#include "muons/region_assessment.hpp"
#include "muons/synthetic_terrain.hpp"
#include "muons/vehicle_profile.hpp"
#include "proto_convert.hpp"

namespace {

// 20 x 20 m of gentle ground with a wall across it: endpoints can be on, off or beside it.
std::shared_ptr<const muons::TerrainMap> fixed_map() {
  static const auto map = muons::TerrainMap::build(muons::synthetic::sample_heightfield(
      -10, -10, 10, 10, 0.15, [](double x, double y) { return (std::abs(x) < 0.3 && y < 4 ? 1.0 : 0.0) + 0.02 * y; }));
  return map;
}

// Its points as a list (the map keeps them tile by tile), for edits.
const muons::PointList& fixed_points() {
  static const muons::PointList pts = [] {
    muons::PointList out;
    fixed_map()->for_each_point([&](uint32_t k) { out.push_back(fixed_map()->points()[k]); });
    return out;
  }();
  return pts;
}

// The request's built-in profile, or the default (an operator's name would be looked up in
// the profile store, which this harness has none of).
const muons::VehicleProfile& profile_of(const std::string& name) {
  const muons::VehicleProfile* p = muons::find_builtin_profile(name);
  return p ? *p : *muons::find_builtin_profile(muons::kDefaultVehicleProfile);
}

}  // namespace

// The map is built once, before the clock of the first input starts (it takes seconds under
// the sanitizers).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  fixed_map();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  namespace v1 = muons::v1;
  try {
    if (data[0] & 1) {
      v1::PlanRequest in;
      if (!in.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
      muons::PlanRequest req = muons::server::to_plan_request(in, profile_of(in.vehicle_profile()));
      // What a request may ask is converted and validated above; the plan itself is held to
      // a short deadline (as an RPC's would) so each input stays fast.
      muons::PlanControl control;
      control.deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(30);
      req.options.time_budget_s = std::min(req.options.time_budget_s, 0.03);
      const muons::PlanResult res = muons::plan(fixed_map(), req, control);
      v1::PlanResponse out;
      muons::server::to_proto(res, req, "fuzz", &out);
    } else if (data[0] & 2) {
      v1::VehicleProfile in;
      if (!in.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
      muons::VehicleProfile p = muons::server::to_profile(in);
      p.validate();
      const std::string json = muons::vehicle_profile_json(p);
      if (muons::vehicle_profile_json(muons::parse_vehicle_profile(json, "fuzz")) != json) __builtin_trap();
    } else if (data[0] & 4) {
      v1::AssessRegionRequest in;
      if (!in.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
      const muons::RegionSpec spec = muons::server::to_region_spec(in, *fixed_map());
      const muons::RegionGrid g = muons::region_grid(spec);
      if (static_cast<double>(g.columns) * g.rows * spec.headings.size() > 4096) return 0;  // keep inputs fast
      const muons::TerrainAssessor ta(fixed_map(), muons::server::to_vehicle(in.vehicle(), profile_of(in.vehicle_profile()).vehicle));
      const muons::RegionAssessment r = muons::assess_region(ta, spec);
      v1::RegionGrid grid;
      muons::server::to_proto(spec, fixed_map()->origin(), &grid);
      v1::RegionRows rows;
      for (const auto& layer : r.layers)
        for (const muons::RegionCell& c : layer) muons::server::to_proto(c, fixed_map()->origin().z(), rows.add_cells());
      if (rows.cells_size() != static_cast<int>(g.columns * g.rows * r.layers.size())) __builtin_trap();
    } else if (data[0] & 8) {
      v1::MapUpdateHeader in;
      if (!in.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
      if (in.remove_size() > 16) return 0;  // keep inputs fast
      muons::MapEdit edit;
      for (int i = 0; i < in.remove_size(); ++i) {
        if (in.remove(i).polygon_size() > 64) return 0;
        edit.remove.push_back(muons::server::to_edit_region(in.remove(i), "header.remove[" + std::to_string(i) + "]"));
      }
      if (in.add_format() != v1::MAP_FORMAT_UNSPECIFIED) {
        const muons::PointList& pts = fixed_points();
        for (std::size_t k = 0; k < pts.size(); k += 97) edit.add.push_back(pts[k] + muons::Point(0, 0, 0.05f));
      }
      if (in.has_sensor_origin())
        edit.sensor_origin = Eigen::Vector3d(in.sensor_origin().x(), in.sensor_origin().y(), in.sensor_origin().z());
      muons::EditReport rep;
      const muons::PointList out = muons::apply_edit(fixed_points(), edit, &rep);
      if (out.size() + rep.removed_in_regions + rep.cleared_by_beams != fixed_points().size() + edit.add.size())
        __builtin_trap();
    } else {
      v1::AssessTerrainRequest in;
      if (!in.ParseFromArray(data + 1, static_cast<int>(size - 1))) return 0;
      if (in.poses_size() > 256) return 0;  // the service caps the count; keep inputs fast
      v1::AssessTerrainResponse out;
      muons::server::assess_poses(fixed_map(), in, profile_of(in.vehicle_profile()), &out);
    }
  } catch (const muons::InputError&) {
    // A clear refusal naming the field.
  }
  return 0;
}
