#pragma once
// DEM GeoTIFFs as maps, through GDAL (its GTiff driver only: an uploaded file never makes GDAL
// open another). Internal to the planner library; load_point_cloud is the public entry point.
#include <optional>
#include <string>

#include "las_reader.hpp"

namespace muons {

// Rasters larger than this are refused (1 km x 1 km at 0.1 m).
inline constexpr double kMaxRasterCells = 1e8;

struct RasterRead {
  PointList points;  // one per valid cell, at the cell's centre, in metres, origin subtracted
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // whole km below the raster's corner, where |x| or |y| > 10 km
  std::size_t cells = 0;   // in the raster
  std::size_t nodata = 0;  // cells left out: the band's nodata value or not finite (holes in the map)
  Georeference georeference;
};

// Band 1 of a GeoTIFF as heights: each valid cell becomes a point at its centre by the
// raster's geotransform (rotation terms included). Units: the CRS's linear unit for x and y,
// the band's unit type for z (else x's), or `units` for all three; no CRS: metres. A
// geographic CRS (degrees) is refused: reproject it first. InputError names the file.
RasterRead read_geotiff(const std::string& path, const std::optional<LengthUnit>& units = std::nullopt);

}  // namespace muons
