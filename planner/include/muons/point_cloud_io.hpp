#pragma once
// Reading and writing point-cloud map files: PCD and PLY through PCL's readers, LAS 1.0-1.4
// (uncompressed) through our own, raw little-endian float32 xyz triples, and DEM GeoTIFFs
// (GDAL; one point per valid cell, nodata cells left as holes). Nothing is dropped silently: non-finite points are
// an error unless the caller asks for them to be removed, and then they are counted.
#include <cstddef>
#include <string>

#include "muons/geometry.hpp"

namespace muons {

enum class CloudFormat { Auto, Pcd, Ply, RawXyz, Las, GeoTiff };

enum class NonFinitePolicy { Reject, Remove };

struct LoadOptions {
  CloudFormat format = CloudFormat::Auto;  // Auto: from the file extension (.pcd, .ply, .las, .xyz/.bin/.raw, .tif)
  NonFinitePolicy non_finite = NonFinitePolicy::Reject;
  bool ground_only = false;  // LAS: keep only points classified ground (ASPRS class 2); others: an error
  // The coordinates' length unit, when the file's own declaration is missing or wrong:
  // "metre"/"m", "foot"/"ft", "us-foot"/"us-ft" (empty: as the file declares; none: metres).
  std::string units;
};

struct LoadReport {
  CloudFormat format = CloudFormat::Auto;  // the format actually read
  std::size_t points_in_file = 0;
  std::size_t non_finite_removed = 0;
  std::size_t not_ground_removed = 0;  // ground_only
  std::size_t nodata_cells = 0;        // GeoTIFF: cells without a height (holes in the map)
  std::size_t bytes = 0;
  // The coordinates' length unit as read (points are converted to metres), and where it
  // came from: "foot, from the GeoTIFF keys", "metre, assumed (the file declares no unit)".
  std::string units = "metre, assumed (the file declares no unit)";
  std::string crs;  // the file's coordinate reference system, e.g. "EPSG:26915"; empty: none declared
  // Metres per unit of the file's x and y, and of its z (what the points were multiplied by):
  // outputs for GIS tools go back to the file's units, those of its CRS.
  double xy_unit_m = 1.0, z_unit_m = 1.0;
};

struct LoadedCloud {
  PointList points;  // float32, in metres (the file's unit converted): `origin` already subtracted
  // Subtracted from every point so float32 keeps millimetres where the file's coordinates
  // are large (LAS in projected coordinates, e.g. UTM x ~ 5e5, y ~ 5e6 m); zero otherwise.
  // Build the map with it (TerrainMap::build) so requests and results stay in the file's frame.
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  LoadReport report;
};

// Throws InputError naming the file on any problem (missing, unreadable, truncated, header
// that disagrees with the data, no x/y/z fields, empty, non-finite points under Reject).
LoadedCloud load_point_cloud(const std::string& path, const LoadOptions& options = {});

// Writes a binary PCD (x y z float32) or raw float32 xyz file; the format comes from
// `format` (Auto: from the extension). PLY is written as binary little endian.
void save_point_cloud(const std::string& path, const PointList& points,
                      CloudFormat format = CloudFormat::Auto);

// Metres per unit of a LoadOptions::units name ("m", "ft", "us-ft", ...); throws InputError
// naming `field` for a name it does not know.
double length_unit_metres(const std::string& units, const std::string& field);

// "pcd", "ply", "las", "xyz"/"raw", "tif"/"tiff"/"geotiff" -> format; throws InputError("format", ...) otherwise.
CloudFormat parse_cloud_format(const std::string& name);
const char* cloud_format_name(CloudFormat format);

}  // namespace muons
