#pragma once
// The paper's seven path-planning parameters, its 20 parameter sets (PS1..PS20, appendix
// table) and the DoPC values it quotes.
#include <optional>
#include <string>
#include <vector>

namespace muons {

struct PlannerParameters {
  double r_exp_birrt = 0;   // r_exp^bi-rrt: Bi-RRT expansion radius (m)
  double k = 0;             // r_near = k * dist(start, goal)
  double r_exp_rrtstar = 0; // r_exp^rrt*: RRT* expansion radius from the nearest vertex (m)
  double alpha = 0;         // weight of the newest vertex count in the RRT* exit average
  double n_max_avg = 0;     // N_max^avg: RRT* exits when the average count exceeds it
  double delta_max = 0;     // LTO initial lateral offset (m)
  double delta_min = 0;     // LTO final lateral offset (m)

  // Throws InputError naming the parameter (non-positive radius, alpha outside (0, 1],
  // N_max <= 0, delta_min > delta_max, NaN anywhere).
  void validate() const;
};

struct ParameterSet {
  std::string name;  // "PS1".."PS20", "DoPC"
  PlannerParameters values;
  std::string note;
};

const std::vector<ParameterSet>& parameter_sets();
// Case-insensitive lookup; nullopt for an unknown name.
std::optional<PlannerParameters> find_parameter_set(const std::string& name);
// The set a plan gets when it names none: the paper's overall best by its ranking of SR, TPL
// and PT over all its missions (its Eq. for the rank; chosen in the paper, not by our results).
inline constexpr const char* kDefaultParameterSet = "PS3";

}  // namespace muons
