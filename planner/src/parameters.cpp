#include "muons/parameters.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "muons/error.hpp"

namespace muons {
namespace {
void finite(const char* name, double v) {
  if (!std::isfinite(v)) throw InputError(name, "must be a finite number, got " + std::to_string(v));
}
void positive(const char* name, double v) {
  finite(name, v);
  if (v <= 0) throw InputError(name, "must be > 0, got " + std::to_string(v));
}
}  // namespace

void PlannerParameters::validate() const {
  positive("r_exp_birrt", r_exp_birrt);
  positive("k", k);
  positive("r_exp_rrtstar", r_exp_rrtstar);
  finite("alpha", alpha);
  if (alpha <= 0 || alpha > 1) throw InputError("alpha", "must be in (0, 1], got " + std::to_string(alpha));
  positive("n_max_avg", n_max_avg);
  positive("delta_max", delta_max);
  positive("delta_min", delta_min);
  if (delta_min > delta_max)
    throw InputError("delta_min", "must not exceed delta_max (" + std::to_string(delta_min) + " > " +
                                      std::to_string(delta_max) + ")");
  // Far beyond the paper's ranges (r_exp < 3 m, k < 0.3, delta < 1 m), and far enough that
  // nothing planned on any map is lost; beyond, samples leave every map by orders of magnitude.
  const auto at_most = [](const char* field, double v, double max) {
    if (v > max) throw InputError(field, "must be at most " + std::to_string(max) + ", got " + std::to_string(v));
  };
  at_most("r_exp_birrt", r_exp_birrt, 1000);
  at_most("k", k, 10);
  at_most("r_exp_rrtstar", r_exp_rrtstar, 1000);
  at_most("delta_max", delta_max, 100);
}

const std::vector<ParameterSet>& parameter_sets() {
  // The paper's appendix table, in its order: r_bi, k, r_rrt*, alpha, N_max, d_max, d_min.
  static const std::vector<ParameterSet> sets = [] {
    const double t[20][7] = {
        {0.50, 0.14, 0.18, 0.19, 43.57, 0.57, 0.09}, {1.56, 0.02, 0.08, 0.30, 34.21, 0.22, 0.06},
        {1.84, 0.21, 0.09, 0.76, 28.40, 0.18, 0.03}, {0.51, 0.09, 0.04, 0.03, 25.09, 0.96, 0.08},
        {1.94, 0.11, 0.12, 0.59, 43.03, 0.77, 0.06}, {2.56, 0.11, 0.07, 0.20, 64.48, 0.29, 0.03},
        {2.38, 0.05, 0.04, 0.47, 31.84, 0.30, 0.10}, {0.82, 0.08, 0.05, 0.26, 67.24, 0.24, 0.05},
        {0.97, 0.09, 0.16, 0.12, 85.46, 0.22, 0.04}, {0.58, 0.06, 0.15, 0.19, 15.40, 0.15, 0.04},
        {1.37, 0.08, 0.21, 0.49, 77.92, 0.80, 0.08}, {1.01, 0.12, 0.14, 0.57, 69.86, 0.91, 0.06},
        {0.87, 0.12, 0.09, 0.49, 52.47, 0.83, 0.07}, {2.83, 0.04, 0.01, 0.11, 98.29, 0.05, 0.02},
        {1.23, 0.14, 0.13, 0.07, 14.64, 0.24, 0.03}, {1.17, 0.02, 0.07, 0.35, 64.91, 0.18, 0.02},
        {1.81, 0.13, 0.12, 0.38, 28.36, 0.29, 0.10}, {0.24, 0.16, 0.19, 0.38, 8.23, 0.36, 0.03},
        {0.65, 0.26, 0.05, 0.26, 62.99, 0.41, 0.03}, {2.20, 0.11, 0.05, 0.77, 89.22, 0.77, 0.04}};
    std::vector<ParameterSet> out;
    for (int i = 0; i < 20; ++i) {
      const double* r = t[i];
      out.push_back({"PS" + std::to_string(i + 1), {r[0], r[1], r[2], r[3], r[4], r[5], r[6]}, "paper appendix table"});
    }
    // DoPC (Kruesi et al. 2017) as quoted by the paper: expansion 0.6 m, r_near 3.6 m (k for a
    // 35 m mission), RRT* expansion 1.8 m, N_max 30, LTO 0.08 / 0.04 m. DoPC gives no alpha;
    // 0.25 is the mean of the paper's alpha distribution.
    out.push_back({"DoPC", {0.6, 3.6 / 35.0, 1.8, 0.25, 30.0, 0.08, 0.04},
                   "Kruesi et al. values quoted by the paper; alpha = 0.25 (not given by DoPC)"});
    return out;
  }();
  return sets;
}

std::optional<PlannerParameters> find_parameter_set(const std::string& name) {
  auto up = [](std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
    return s;
  };
  for (const auto& set : parameter_sets())
    if (up(set.name) == up(name)) return set.values;
  return std::nullopt;
}

}  // namespace muons
