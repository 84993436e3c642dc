// The built-in TA criteria and their order. A new built-in criterion is its file beside
// these, its factory declared and listed here. Callers add their own to a copy of the list
// (TerrainAssessor's and PlanRequest's criteria).
#include "muons/ta_criterion.hpp"

namespace muons {

std::shared_ptr<const TaCriterion> coverage_criterion();
std::shared_ptr<const TaCriterion> obstacle_criterion();
std::shared_ptr<const TaCriterion> roll_criterion();
std::shared_ptr<const TaCriterion> pitch_criterion();
std::shared_ptr<const TaCriterion> roughness_criterion();
std::shared_ptr<const TaCriterion> clearance_criterion();
std::shared_ptr<const TaCriterion> rough_climb_criterion();
std::shared_ptr<const TaCriterion> ta_cost_criterion();

const TaCriteria& standard_ta_criteria() {
  static const TaCriteria criteria = {coverage_criterion(),  obstacle_criterion(),  roll_criterion(),
                                      pitch_criterion(),     roughness_criterion(), clearance_criterion(),
                                      rough_climb_criterion(), ta_cost_criterion()};
  return criteria;
}

}  // namespace muons
