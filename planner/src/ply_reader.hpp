#pragma once
// PLY reader (ascii, binary little and big endian; the vertex element). Internal to the
// planner library; load_point_cloud is the public entry point.
#include <string>

#include "muons/geometry.hpp"

namespace muons {

// x, y, z of every vertex of the PLY file `path` whose bytes are `data`. Throws InputError
// naming the file and the problem.
PointList read_ply(const std::string& path, const std::string& data);

}  // namespace muons
