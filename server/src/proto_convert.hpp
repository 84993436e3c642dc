#pragma once
// Conversions between the muons.v1 messages and the planner's types. Request conversions
// validate and throw InputError naming the message field.
#include "map_store.hpp"
#include "muons/planner.hpp"
#include "muons/region_assessment.hpp"
#include "muons/vehicle_profile.hpp"
#include "muons/v1/planning.pb.h"

namespace muons::server {

// The profile's vehicle and planner settings, then the request's: its set fields override.
PlanRequest to_plan_request(const v1::PlanRequest& in, const VehicleProfile& profile);
// `base` with the message's set fields, validated.
VehicleModel to_vehicle(const v1::VehicleLimits& in, VehicleModel base);
// A profile from the API: unset vehicle fields are the paper's Husky's, unset planner
// settings the measured ones (husky's). Not validated (ProfileStore::put does it).
VehicleProfile to_profile(const v1::VehicleProfile& in);
void to_proto(const VehicleModel& in, v1::VehicleLimits* out);
void to_proto(const VehicleProfile& in, bool builtin, v1::VehicleProfile* out);
CloudFormat to_cloud_format(v1::MapFormat f);
// An update's region in the map file's frame (a box or a polygon), checked; `field` names it.
EditRegion to_edit_region(const v1::MapRegion& in, const std::string& field);
v1::MapFormat to_map_format(CloudFormat f);

void to_proto(const PlanResult& in, const PlanRequest& request, const std::string& map_id, v1::PlanResponse* out);
void to_proto(const PhaseStats& in, v1::PhaseStats* out);
void to_proto(const PathImprovement& in, v1::PathImprovement* out);
void to_proto(const Pose& in, v1::Pose* out);
void to_proto(const Assessment& in, v1::TerrainAssessment* out);
void to_proto(const MapRecord& in, v1::MapInfo* out);
void to_proto(const PlannerParameters& in, v1::PlannerParameters* out);
v1::PlanOutcome to_proto(PlanOutcome outcome);

// AssessTerrain's work on a loaded map: validates every pose (InputError names it), assesses
// it in the map file's frame and appends the results to `out`. Returns how many passed.
int assess_poses(const std::shared_ptr<const TerrainMap>& map, const v1::AssessTerrainRequest& in,
                 const VehicleProfile& profile, v1::AssessTerrainResponse* out);

// AssessRegion's grid in the map's own frame (TerrainMap::origin subtracted): the box
// defaults to the map's bounds, the resolution to 0.5 m, the headings to worst over 8;
// InputError names the field (headings and worst_over_headings together are refused).
RegionSpec to_region_spec(const v1::AssessRegionRequest& in, const TerrainMap& map);
// The grid in the map file's frame; `out`'s map_id, crs and profile are the caller's.
void to_proto(const RegionSpec& spec, const Eigen::Vector3d& origin, v1::RegionGrid* out);
void to_proto(const RegionCell& in, double origin_z, v1::RegionCell* out);

}  // namespace muons::server
