#include "geotiff_reader.hpp"

#include <ogr_spatialref.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <memory>
#include <vector>

#include "gdal_support.hpp"
#include "muons/error.hpp"

namespace muons {
namespace {

// A unit name as GDAL gives it ("metre", "US survey foot", "ftUS", "feet") -> LengthUnit,
// through the LAS reader's table with GDAL's own spellings first.
std::optional<LengthUnit> unit_named(const std::string& name) {
  std::string n = name;
  std::transform(n.begin(), n.end(), n.begin(), [](unsigned char c) { return std::tolower(c); });
  if (n == "ftus") n = "us-ft";
  if (n == "feet") n = "foot";
  return known_unit(n);
}

}  // namespace

RasterRead read_geotiff(const std::string& path, const std::optional<LengthUnit>& units) {
  gdal::gtiff_driver();
  gdal::Quiet quiet;
  const char* const drivers[] = {"GTiff", nullptr};
  const char* const no_siblings[] = {nullptr};  // nor any file beside it (.aux.xml, .ovr)
  std::unique_ptr<GDALDataset> ds(
      GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY, drivers, nullptr, no_siblings));
  if (!ds) throw InputError(path, "not a readable GeoTIFF" + gdal::Quiet::last());
  if (ds->GetRasterCount() < 1) throw InputError(path, "the GeoTIFF has no raster band");
  const int w = ds->GetRasterXSize(), h = ds->GetRasterYSize();
  if (static_cast<double>(w) * h > kMaxRasterCells)
    throw InputError(path, std::to_string(w) + " x " + std::to_string(h) + " cells, more than " +
                               std::to_string(static_cast<long long>(kMaxRasterCells)) + ": tile it (gdal_retile.py)");
  double gt[6];
  if (ds->GetGeoTransform(gt) != CE_None)
    throw InputError(path, "the GeoTIFF has no geotransform: where its cells lie is unknown");
  if (gt[1] == 0 && gt[2] == 0) throw InputError(path, "the geotransform's cell size is zero");

  RasterRead out;
  Georeference& g = out.georeference;
  if (const OGRSpatialReference* srs = ds->GetSpatialRef()) {
    if (srs->IsGeographic())
      throw InputError(path, "the raster's coordinates are geographic (degrees): reproject it to a projected CRS "
                             "in metres or feet first (e.g. gdalwarp -t_srs EPSG:326xx)");
    const char* name = nullptr;
    const double m = srs->GetLinearUnits(&name);
    g.horizontal = unit_named(name ? name : "").value_or(LengthUnit{name ? name : "unit", m});
    g.horizontal.metres = m;
    g.unit_source = "CRS";
    const char* auth = srs->GetAuthorityName(nullptr);
    const char* code = srs->GetAuthorityCode(nullptr);
    if (auth && code) g.crs = std::string(auth) + ":" + code + (srs->GetName() ? std::string(" (") + srs->GetName() + ")" : "");
    else if (srs->GetName()) g.crs = srs->GetName();
  }
  GDALRasterBand* band = ds->GetRasterBand(1);
  const auto z_unit = unit_named(band->GetUnitType());
  g.vertical = z_unit ? *z_unit : g.horizontal;
  if (z_unit && g.unit_source == "assumed") g.unit_source = "band's unit";
  if (units) {
    g.horizontal = g.vertical = *units;
    g.unit_source = "override";
  }
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  const double scale = band->GetScale(), offset = band->GetOffset();
  const double hm = g.horizontal.metres, vm = g.vertical.metres;

  out.cells = static_cast<std::size_t>(w) * h;
  out.origin = local_origin(Eigen::Vector3d(gt[0] * hm, gt[3] * hm, 0));
  std::vector<double> row(w);
  out.points.reserve(out.cells);
  for (int j = 0; j < h; ++j) {
    if (band->RasterIO(GF_Read, 0, j, w, 1, row.data(), w, 1, GDT_Float64, 0, 0) != CE_None)
      throw InputError(path, "cannot read row " + std::to_string(j) + gdal::Quiet::last());
    for (int i = 0; i < w; ++i) {
      const double v = row[i];
      if (!std::isfinite(v) || (has_nodata && (v == nodata || (std::isnan(nodata) && std::isnan(v))))) {
        ++out.nodata;
        continue;
      }
      const double px = i + 0.5, py = j + 0.5;
      const Eigen::Vector3d p((gt[0] + px * gt[1] + py * gt[2]) * hm, (gt[3] + px * gt[4] + py * gt[5]) * hm,
                              (v * scale + offset) * vm);
      out.points.emplace_back((p - out.origin).cast<float>());
    }
  }
  if (out.points.empty())
    throw InputError(path, "the map is empty: every one of the " + std::to_string(out.cells) + " cells is nodata");
  return out;
}

}  // namespace muons
