#pragma once
// Results GIS tools open on top of the source data: a TA raster as a GeoTIFF and a planned
// path as GeoJSON, both in the map file's coordinates and with its CRS when it declared one.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "muons/region_assessment.hpp"

namespace muons {

// Six Float32 bands per layer, named in their descriptions: verdict (the index of
// region.verdicts, listed in the band's metadata), roll and pitch (rad), roughness (m), points,
// level (m); NaN (the nodata value) where no surface was found. North-up geotransform from
// the grid. `crs` as MapInfo gives it ("EPSG:26915 (NAD83 / UTM zone 15N)"): its EPSG code
// is written; empty or a name GDAL does not know: no CRS (the name goes in the metadata).
// InputError(path, ...) when the file cannot be written.
// `xy_unit_m` (MapInfo.xy_unit_m): the geotransform is in the file's units, so that the raster
// lies on its source data (the bands stay in metres and radians).
void write_region_geotiff(const std::string& path, const RegionAssessment& region, const std::string& crs,
                          double xy_unit_m = 1.0);

// A GeoJSON FeatureCollection: the path as a LineString of [x, y, z], the start and goal as
// Points, `properties` (name, JSON value) on the path; the CRS, when it has an EPSG code, as
// the "crs" member QGIS and GDAL read (urn:ogc:def:crs:EPSG::N; a compound CRS's horizontal part).
// Coordinates are divided by the units (MapInfo.xy_unit_m, z_unit_m): the file's own, its CRS's.
std::string path_geojson(const std::vector<Eigen::Vector3d>& path, const std::string& crs,
                         const std::vector<std::pair<std::string, std::string>>& properties = {},
                         double xy_unit_m = 1.0, double z_unit_m = 1.0);

// "EPSG:26915 (NAD83 / ...)" -> "26915" (compound "EPSG:6340+5703" -> "6340+5703"); "" otherwise.
std::string epsg_code(const std::string& crs);

}  // namespace muons
