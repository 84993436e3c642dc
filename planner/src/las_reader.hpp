#pragma once
// ASPRS LAS 1.0-1.4, point formats 0-10, uncompressed: our own reader, written from the
// specification (ASPRS "LAS Specification 1.4 - R15"). Internal to the planner library;
// load_point_cloud is the public entry point.
#include <cstddef>
#include <optional>
#include <string>

#include "muons/geometry.hpp"

namespace muons {

// A length unit: its name and how many metres one of it is.
struct LengthUnit {
  std::string name = "metre";
  double metres = 1.0;
};

// What the file says of its coordinates: the linear units of x/y and of z (converted to
// metres on reading) and where that came from, and the coordinate reference system's name.
struct Georeference {
  LengthUnit horizontal, vertical;
  std::string unit_source = "assumed";  // "GeoTIFF keys", "WKT", "assumed" (none declared), "override"
  std::string crs;                      // e.g. "EPSG:26915" or the WKT's name; empty: none declared
};

struct LasRead {
  PointList points;                // in metres, origin subtracted
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // whole km below the first point, where |x| or |y| > 10 km
  std::size_t points_in_file = 0;  // the header's count (all classes)
  std::size_t not_ground = 0;      // dropped by ground_only
  Georeference georeference;
};

// A unit from its name when the name is a known one ("metre", "ft", "US survey foot", ...; some
// writers get the factor wrong: PDAL's test1_4.las says "US survey foot", 1.0); nullopt otherwise.
std::optional<LengthUnit> known_unit(const std::string& name);

// float32 has 1 mm steps up to 16 km: a file whose x or y (from its first point or corner,
// in metres) passes 10 km gets a local origin of whole km below it, else none.
Eigen::Vector3d local_origin(const Eigen::Vector3d& first);

// "metre", "m", "foot", "ft", "us-foot", "us-ft" -> the unit; InputError naming `field` otherwise.
LengthUnit parse_length_unit(const std::string& name, const std::string& field);

// Reads `path` (`size` bytes). Coordinates are X * scale + offset, as the header says. With
// ground_only, keeps only points of ASPRS class 2 (ground). Throws InputError naming the
// file and the problem: not LAS, LAZ (compressed), unknown version or point format, a record
// shorter than its format, VLRs overrunning the point data, truncation, no points.
// Coordinates are converted to metres with the units the file declares (its GeoTIFF keys
// ProjLinearUnits / VerticalUnits, else its OGC WKT record; none: metres), or with `units`
// when given; a file whose coordinates are geographic (degrees) is refused.
LasRead read_las(const std::string& path, std::size_t size, bool ground_only,
                 const std::optional<LengthUnit>& units = std::nullopt);

}  // namespace muons
