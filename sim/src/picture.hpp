#pragma once
// Pictures of a terrain (hill-shaded elevation) with its missions, numbered, and optionally a
// planned path, a driven trajectory and TA's verdicts on the lidar map; with a legend, a scale
// bar and a north arrow (muons/canvas.hpp). Written as PNG.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "heightmap.hpp"
#include "missions.hpp"
#include "muons/region_assessment.hpp"

namespace muons::sim {

struct Overlay {
  std::vector<Eigen::Vector3d> planned, driven;
  std::optional<RegionAssessment> ta;  // failing cells tinted with their verdict's colour (layer 0)
  std::string title;                   // the panel's first line (e.g. the terrain's label)
};

// One pixel per `metres_per_pixel`; starts are green, goals red, both numbered, straight lines
// white, the planned path blue, the driven trajectory yellow.
void write_terrain_png(const std::string& path, const Heightmap& h, const std::vector<Mission>& missions,
                       const Overlay& overlay = {}, double metres_per_pixel = 0.1);

}  // namespace muons::sim
