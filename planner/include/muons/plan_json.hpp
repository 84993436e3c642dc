#pragma once
// JSON rendering of a plan result (for muons-plan --out and scripts).
#include <string>

#include "muons/planner.hpp"

namespace muons {

// s with the characters JSON strings cannot hold as they are escaped (no quotes around it).
std::string json_escape(const std::string& s);

std::string plan_result_json(const PlanResult& result, const PlanRequest& request,
                             const std::string& params_name);

}  // namespace muons
