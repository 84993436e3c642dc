#pragma once
// What the benchmarks share: random missions on a map, percentiles, the machine's name.
#include <cstdint>
#include <string>
#include <vector>

#include "muons/terrain_assessor.hpp"

namespace muons::bench {

struct Mission {
  double sx, sy, gx, gy;
};

// Random missions of the given length whose start and goal pass TA facing each other,
// at least 3 m inside the map. InputError (--size or --missions) when fewer than n are found.
std::vector<Mission> random_missions(const TerrainAssessor& ta, int n, double distance, uint64_t seed);

double percentile(std::vector<double> v, double q);  // linear interpolation, as numpy's default
std::string cpu_model();

}  // namespace muons::bench
