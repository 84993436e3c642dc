#pragma once
// PCD reader (DATA ascii, binary, binary_compressed). Internal to the planner library;
// load_point_cloud is the public entry point.
#include <string>

#include "muons/geometry.hpp"

namespace muons {

// x, y, z of every point of the PCD file `path` whose bytes are `data`. Throws InputError
// naming the file and the problem (header, truncation, corrupt compression, non-numbers).
PointList read_pcd(const std::string& path, const std::string& data);

}  // namespace muons
