#pragma once
// A picture of a region as TA judges it (muons-client assess-map): one colour per verdict,
// darker where the ground is steeper, a planned path and its endpoints on top, and a side
// panel with a title, the legend, a scale bar and a north arrow. North is up.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "muons/canvas.hpp"
#include "muons/region_assessment.hpp"

namespace muons {

struct RegionPictureOptions {
  int layer = 0;                               // which layer of the region to draw
  std::vector<std::string> title;              // lines at the top of the panel
  std::vector<Eigen::Vector2d> path;           // waypoints, in the region's frame
  std::optional<Eigen::Vector2d> start, goal;  // drawn as S and G (default: the path's ends)
  int map_pixels = 1000;                       // about this many pixels on the map's longer side
};

// A verdict's colour (traversable green, roll orange, pitch yellow, rough purple, obstacle
// red, hole dark grey, off_map white, sparse light blue, ...; unknown names a fixed blue).
Rgb verdict_colour(const std::string& verdict);

Canvas region_picture(const RegionAssessment& region, const RegionPictureOptions& options = {});
// The picture as PNG; InputError(path, ...) when it cannot be written.
void write_region_png(const std::string& path, const RegionAssessment& region, const RegionPictureOptions& options = {});

}  // namespace muons
