#pragma once
// Pictures of a terrain (hill-shaded elevation) with its missions and, optionally, a planned
// path and a driven trajectory, written as PNG.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "heightmap.hpp"
#include "missions.hpp"

namespace muons::sim {

struct Overlay {
  std::vector<Eigen::Vector3d> planned, driven;
};

// One pixel per `metres_per_pixel`; starts are green, goals red, straight lines white, the
// planned path blue, the driven trajectory yellow.
void write_terrain_png(const std::string& path, const Heightmap& h, const std::vector<Mission>& missions,
                       const Overlay& overlay = {}, double metres_per_pixel = 0.1);

// A minimal PNG encoder (8-bit RGB) with zlib.
void write_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);

}  // namespace muons::sim
