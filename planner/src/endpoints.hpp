#pragma once
// A plan's endpoints (internal to the planner library): where the start and the goal lie on
// the map (a requested level, or the top surface), whether TA lets the vehicle stand there,
// and the request's ways past a refusal: a goal tolerance (the nearest pose that passes) and
// a start footprint forgiven (the vehicle is already there).
#include <Eigen/Core>
#include <optional>

#include "muons/planner.hpp"

namespace muons {

// InputError naming the field unless the endpoints and the goal tolerance are usable numbers.
void validate_endpoints(const PlanRequest& req);

// The surface points the phases join (ends[0] the start, ends[1] the goal), with the
// endpoints' assessments, a goal substitute, a forgiven start and their message in `res`; or
// the outcome that ends the plan before it begins. May forgive the start's footprint in `ta`.
std::optional<PlanOutcome> resolve_endpoints(TerrainAssessor& ta, const PlanRequest& req, PlanResult& res,
                                             Eigen::Vector3d ends[2]);

}  // namespace muons
