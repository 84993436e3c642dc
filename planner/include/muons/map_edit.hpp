#pragma once
// An edit of a map's points, as robots that map while they drive send them: regions whose
// points are removed (a gate that opened, a pile that was moved), then a new scan added. With
// the scan's sensor origin, old points its beams passed through are cleared as well: the
// space the sensor saw through is free now (OctoMap's free-space rule, on points).
//
// Edits work on the raw points a map is built from (TerrainMap::build), in the map's local
// coordinates; the result is a new point list, so a map already in use stays as it was.
#include <cstddef>
#include <optional>
#include <vector>

#include "muons/geometry.hpp"
#include "muons/point_tiles.hpp"

namespace muons {

// A prism: a polygon in the xy plane (a box is four corners), between optional heights.
struct EditRegion {
  std::vector<Eigen::Vector2d> polygon;  // in order, either way round; at least 3, some area
  std::optional<double> z_min, z_max;    // unset: unbounded
};

struct MapEdit {
  std::vector<EditRegion> remove;
  PointList add;
  std::optional<Eigen::Vector3d> sensor_origin;  // where `add` was scanned from
  // A beam clears an old point within this distance (m) of it, at or above the beam (a beam
  // that passes over a point, grazing the ground, leaves it)...
  double clear_radius = 0.05;
  // ...that lies more than this (m) before where it ended: beams graze the ground near their
  // end, where the scan's own points replace what they clear.
  double clear_margin = 0.5;
};

struct EditReport {
  std::size_t removed_in_regions = 0;
  std::size_t cleared_by_beams = 0;
  std::size_t added = 0;
};

// Throws InputError naming the field ("remove[2].polygon", "sensor_origin", "add") when a
// region has fewer than 3 corners, no area, non-finite corners or an empty z range, when an
// added point is not finite, or when the edit changes nothing.
void validate_edit(const MapEdit& edit);

// Whether (x, y, z) lies in the region (on its border counts as inside).
bool region_contains(const EditRegion& region, double x, double y, double z);

// `points` with the edit applied: points in any removal region dropped, then points the new
// scan's beams passed through (when it has a sensor origin), then the scan appended. The
// order of the points kept is theirs. Validates first. `removed` (if given) receives the points
// dropped, in their order: with edit.add, what TerrainMap::update needs to know was changed.
PointList apply_edit(const PointList& points, const MapEdit& edit, EditReport* report = nullptr,
                     PointList* removed = nullptr);

// The same on points held in squares (a map's raw points between updates): the squares the
// edit cannot reach are shared with `points`, the others copied without what it removed and
// with the scan's points in them appended. The same points as the flat apply_edit, square by
// square.
PointTiles apply_edit(const PointTiles& points, const MapEdit& edit, EditReport* report = nullptr,
                      PointList* removed = nullptr);

}  // namespace muons
