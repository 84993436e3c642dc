#pragma once
// Radius queries on the same points and the same query set through our column grid and
// two peers (nanoflann, PCL's KdTreeFLANN), timed side by side.
#include <string>
#include <vector>

#include "muons/geometry.hpp"

namespace muons::bench {

struct IndexTiming {
  std::string name;
  double build_ms = 0;
  double query_us = 0;        // mean time per radius query
  double mean_neighbours = 0; // a check that every index answers the same question
};

std::vector<IndexTiming> compare_indexes(const PointList& points, float radius, std::size_t queries, uint64_t seed);

}  // namespace muons::bench
