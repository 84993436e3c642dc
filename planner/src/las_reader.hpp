#pragma once
// ASPRS LAS 1.0-1.4, point formats 0-10, uncompressed: our own reader, written from the
// specification (ASPRS "LAS Specification 1.4 - R15"). Internal to the planner library;
// load_point_cloud is the public entry point.
#include <cstddef>
#include <string>

#include "muons/geometry.hpp"

namespace muons {

struct LasRead {
  PointList points;                // origin subtracted
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // whole km below the first point, where |x| or |y| > 10 km
  std::size_t points_in_file = 0;  // the header's count (all classes)
  std::size_t not_ground = 0;      // dropped by ground_only
};

// Reads `path` (`size` bytes). Coordinates are X * scale + offset, as the header says. With
// ground_only, keeps only points of ASPRS class 2 (ground). Throws InputError naming the
// file and the problem: not LAS, LAZ (compressed), unknown version or point format, a record
// shorter than its format, VLRs overrunning the point data, truncation, no points.
LasRead read_las(const std::string& path, std::size_t size, bool ground_only);

}  // namespace muons
