#include "muons/geo_export.hpp"

#include <ogr_spatialref.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "gdal_support.hpp"
#include "muons/error.hpp"
#include "muons/plan_json.hpp"

namespace muons {

std::string epsg_code(const std::string& crs) {
  if (crs.rfind("EPSG:", 0) != 0) return "";
  std::string code;
  for (std::size_t i = 5; i < crs.size() && (std::isdigit(static_cast<unsigned char>(crs[i])) || crs[i] == '+'); ++i)
    code += crs[i];
  return code;
}

void write_region_geotiff(const std::string& path, const RegionAssessment& region, const std::string& crs,
                          double xy_unit_m) {
  const RegionGrid& g = region.grid;
  if (!(xy_unit_m > 0) || !std::isfinite(xy_unit_m)) throw InputError("xy_unit_m", "must be a positive number of metres");
  gdal::Quiet quiet;
  GDALDriver* drv = gdal::gtiff_driver();
  if (!drv) throw std::runtime_error("GDAL has no GTiff driver");
  constexpr int kBands = 6;
  const int bands = kBands * static_cast<int>(region.layers.size());
  char** options = CSLSetNameValue(nullptr, "COMPRESS", "DEFLATE");
  options = CSLSetNameValue(options, "TILED", "YES");
  std::unique_ptr<GDALDataset> ds(drv->Create(path.c_str(), g.columns, g.rows, bands, GDT_Float32, options));
  CSLDestroy(options);
  if (!ds) throw InputError(path, "cannot write the GeoTIFF" + gdal::Quiet::last());
  const double u = xy_unit_m;
  double gt[6] = {g.min_x / u, g.resolution / u, 0, g.max_y / u, 0, -g.resolution / u};
  ds->SetGeoTransform(gt);
  if (const std::string code = epsg_code(crs); !code.empty()) {
    // A compound code whose vertical part PROJ does not know (LAS files often name the vertical
    // datum, 5103, where the vertical CRS, 5703, belongs) falls back to its horizontal part.
    OGRSpatialReference srs;
    if (srs.SetFromUserInput(("EPSG:" + code).c_str()) == OGRERR_NONE ||
        srs.SetFromUserInput(("EPSG:" + code.substr(0, code.find('+'))).c_str()) == OGRERR_NONE)
      ds->SetSpatialRef(&srs);
  }
  if (!crs.empty()) ds->SetMetadataItem("MUONS_CRS", crs.c_str());
  std::string names;
  for (std::size_t v = 0; v < region.verdicts.size(); ++v) names += (v ? "," : "") + std::to_string(v) + "=" + region.verdicts[v];
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const char* quantity[kBands] = {"verdict", "roll_rad", "pitch_rad", "roughness_m", "points", "level_m"};
  std::vector<float> buf(static_cast<std::size_t>(g.columns) * g.rows);
  for (std::size_t l = 0; l < region.layers.size(); ++l) {
    char heading[64] = "";
    if (region.worst) std::snprintf(heading, sizeof heading, " (worst over %zu headings)", region.headings.size());
    else std::snprintf(heading, sizeof heading, " (heading %.4f rad)", region.headings.at(l));
    for (int q = 0; q < kBands; ++q) {
      for (std::size_t i = 0; i < buf.size(); ++i) {
        const RegionCell& c = region.layers[l][i];
        const bool surface = std::isfinite(c.level);
        const float values[kBands] = {static_cast<float>(c.verdict), c.roll, c.pitch, c.roughness, static_cast<float>(c.points), c.level};
        buf[i] = (q == 0 || q == 4 || surface) ? values[q] : nan;
      }
      GDALRasterBand* b = ds->GetRasterBand(static_cast<int>(l) * kBands + q + 1);
      b->SetDescription((std::string(quantity[q]) + heading).c_str());
      b->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
      if (q == 0) b->SetMetadataItem("VERDICTS", names.c_str());
      if (b->RasterIO(GF_Write, 0, 0, g.columns, g.rows, buf.data(), g.columns, g.rows, GDT_Float32, 0, 0) != CE_None)
        throw InputError(path, "cannot write band " + std::to_string(l * kBands + q + 1) + gdal::Quiet::last());
    }
  }
  CPLErrorReset();
  ds.reset();  // closing writes the rest
  if (CPLGetLastErrorType() >= CE_Failure) throw InputError(path, "cannot finish the GeoTIFF" + gdal::Quiet::last());
}

namespace {

std::string coordinates(const Eigen::Vector3d& p, double xy_unit_m, double z_unit_m) {
  char b[96];
  std::snprintf(b, sizeof b, "[%.4f, %.4f, %.4f]", p.x() / xy_unit_m, p.y() / xy_unit_m, p.z() / z_unit_m);
  return b;
}

}  // namespace

std::string path_geojson(const std::vector<Eigen::Vector3d>& path, const std::string& crs,
                         const std::vector<std::pair<std::string, std::string>>& properties, double xy_unit_m,
                         double z_unit_m) {
  for (const auto& [u, name] : {std::pair{xy_unit_m, "xy_unit_m"}, {z_unit_m, "z_unit_m"}})
    if (!(u > 0) || !std::isfinite(u)) throw InputError(name, "must be a positive number of metres");
  std::string out = "{\n  \"type\": \"FeatureCollection\",\n";
  const std::string code = epsg_code(crs).substr(0, epsg_code(crs).find('+'));  // a compound CRS: its horizontal part
  if (!code.empty())
    out += "  \"crs\": {\"type\": \"name\", \"properties\": {\"name\": \"urn:ogc:def:crs:EPSG::" + code + "\"}},\n";
  out += "  \"features\": [\n";
  std::string props = "\"role\": \"path\"";
  for (const auto& [k, v] : properties) props += ", \"" + json_escape(k) + "\": " + v;
  out += "    {\"type\": \"Feature\", \"properties\": {" + props + "},\n     \"geometry\": {\"type\": \"LineString\", \"coordinates\": [";
  for (std::size_t i = 0; i < path.size(); ++i) out += (i ? ", " : "") + coordinates(path[i], xy_unit_m, z_unit_m);
  out += "]}}";
  if (!path.empty())
    for (const auto& [role, p] : {std::pair{"start", path.front()}, {"goal", path.back()}})
      out += ",\n    {\"type\": \"Feature\", \"properties\": {\"role\": \"" + std::string(role) +
             "\"}, \"geometry\": {\"type\": \"Point\", \"coordinates\": " + coordinates(p, xy_unit_m, z_unit_m) + "}}";
  out += "\n  ]\n}\n";
  return out;
}

}  // namespace muons
