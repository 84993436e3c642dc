// GeoTIFF DEMs in (written here by GDAL, with nodata), TA rasters out (read back by GDAL),
// plans as GeoJSON (read back by GDAL's GeoJSON driver).
#include <gdal_priv.h>
#include <ogrsf_frmts.h>
#include <ogr_spatialref.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <memory>

#include "muons/error.hpp"
#include "muons/geo_export.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/region_assessment.hpp"
#include "test_maps.hpp"
#include "../support/dem_writer.hpp"

namespace muons {
namespace {

using test::Dem;
using test::write_dem;

TEST(GeoTiff, ADemLoadsAsOnePointPerValidCellAtItsCentre) {
  test::TempDir dir;
  const Dem d;
  write_dem(dir.file("dem.tif"), d);
  const LoadedCloud c = load_point_cloud(dir.file("dem.tif"));
  EXPECT_EQ(c.report.format, CloudFormat::GeoTiff);
  int holes = 0;
  for (int j = 0; j < d.h; ++j)
    for (int i = 0; i < d.w; ++i) holes += d.hole(i, j);
  ASSERT_EQ(c.points.size(), static_cast<std::size_t>(d.w * d.h - holes));
  EXPECT_EQ(c.report.nodata_cells, static_cast<std::size_t>(holes));
  EXPECT_EQ(c.report.crs.rfind("EPSG:26915", 0), 0u) << c.report.crs;
  EXPECT_EQ(c.report.units, "metre, from the file's CRS");
  EXPECT_GT(c.origin.x(), 0);  // UTM: a local origin keeps float32 at millimetres
  // Every point sits on a cell centre, its height the cell's (within 1 cm after the origin).
  std::size_t k = 0;
  for (int j = 0; j < d.h; ++j)
    for (int i = 0; i < d.w; ++i) {
      if (d.hole(i, j)) continue;
      const Eigen::Vector3d p = c.points[k++].cast<double>() + c.origin;
      ASSERT_NEAR(p.x(), d.x0 + (i + 0.5) * d.cell, 0.01);
      ASSERT_NEAR(p.y(), d.y0 - (j + 0.5) * d.cell, 0.01);
      ASSERT_NEAR(p.z(), d.height(i, j), 0.01);
    }
}

TEST(GeoTiff, FeetAreConvertedAndGeographicRastersRefused) {
  test::TempDir dir;
  Dem feet;
  feet.crs = "EPSG:2903";  // NAD83(HARN) / New Mexico Central (ftUS)
  feet.x0 = 1639600, feet.y0 = 1454700, feet.cell = 2.0;
  write_dem(dir.file("feet.tif"), feet);
  const LoadedCloud c = load_point_cloud(dir.file("feet.tif"));
  const double ft = 1200.0 / 3937.0;
  EXPECT_NEAR(c.report.xy_unit_m, ft, 1e-9);
  EXPECT_NE(c.report.units.find("foot"), std::string::npos) << c.report.units;
  const Eigen::Vector3d p0 = c.points[0].cast<double>() + c.origin;
  EXPECT_NEAR(p0.x(), (feet.x0 + 0.5 * feet.cell) * ft, 0.01);
  EXPECT_NEAR(p0.z(), feet.height(0, 0) * ft, 0.01);  // the band has no unit of its own: the CRS's

  Dem degrees;
  degrees.crs = "EPSG:4326";
  degrees.x0 = -106.5, degrees.y0 = 35.1, degrees.cell = 1e-5;
  write_dem(dir.file("deg.tif"), degrees);
  try {
    load_point_cloud(dir.file("deg.tif"));
    FAIL() << "a geographic raster was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("geographic"), std::string::npos) << e.what();
  }
  // Not a GeoTIFF at all, and one that is all nodata: named errors, never a crash.
  std::ofstream(dir.file("junk.tif")) << "II*\0 this is not a tiff";
  EXPECT_THROW(load_point_cloud(dir.file("junk.tif")), InputError);
  Dem empty;
  empty.nodata = 200.0;
  empty.w = empty.h = 1;
  write_dem(dir.file("empty.tif"), empty);  // its one cell holds the nodata value
  EXPECT_THROW(load_point_cloud(dir.file("empty.tif")), InputError);
}

TEST(GeoTiff, TheTaRasterOpensInGdalOnItsSourceData) {
  test::TempDir dir;
  Dem d;
  d.crs = "EPSG:2903";
  d.x0 = 1639600, d.y0 = 1454700, d.cell = 1.0;
  write_dem(dir.file("dem.tif"), d);
  LoadedCloud c = load_point_cloud(dir.file("dem.tif"));
  const double ft = c.report.xy_unit_m;
  const auto map = TerrainMap::build(std::move(c.points), {}, c.origin);
  const TerrainAssessor ta(map, VehicleModel{});
  RegionSpec spec;  // in the map's frame: the file's coordinates in metres, less the origin
  spec.min_x = (d.x0 + 4) * ft - c.origin.x(), spec.max_x = spec.min_x + 12;
  spec.max_y = (d.y0 - 4) * ft - c.origin.y(), spec.min_y = spec.max_y - 8;
  spec.resolution = 0.5;
  spec.headings = {0.0, 1.0};
  RegionAssessment r = assess_region(ta, spec);
  r.grid.min_x += c.origin.x(), r.grid.max_y += c.origin.y();  // as the service sends it: the file's frame
  // As MapInfo names 4_6_crop.las's CRS: a compound code with a vertical datum PROJ refuses.
  write_region_geotiff(dir.file("ta.tif"), r, "EPSG:2903+5103", ft);

  GDALAllRegister();
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(GDALOpen(dir.file("ta.tif").c_str(), GA_ReadOnly)));
  ASSERT_TRUE(ds);
  EXPECT_EQ(ds->GetRasterXSize(), 24);
  EXPECT_EQ(ds->GetRasterYSize(), 16);
  EXPECT_EQ(ds->GetRasterCount(), 12);  // 6 bands x 2 headings
  double gt[6];
  ASSERT_EQ(ds->GetGeoTransform(gt), CE_None);
  EXPECT_NEAR(gt[0], d.x0 + 4, 0.01);  // in feet again: on the source raster
  EXPECT_NEAR(gt[3], d.y0 - 4, 0.01);
  EXPECT_NEAR(gt[1], 0.5 / ft, 1e-6);
  EXPECT_NEAR(gt[5], -0.5 / ft, 1e-6);
  ASSERT_TRUE(ds->GetSpatialRef());
  EXPECT_STREQ(ds->GetSpatialRef()->GetAuthorityCode(nullptr), "2903");
  EXPECT_STREQ(ds->GetRasterBand(1)->GetDescription(), "verdict (heading 0.0000 rad)");
  EXPECT_STREQ(ds->GetRasterBand(12)->GetDescription(), "level_m (heading 1.0000 rad)");
  EXPECT_NE(std::string(ds->GetRasterBand(1)->GetMetadataItem("VERDICTS")).find("0=traversable"), std::string::npos);
  // The bands hold the cells: level and verdict of a few, read back through GDAL.
  std::vector<float> level(24 * 16), verdict(24 * 16);
  ASSERT_EQ(ds->GetRasterBand(6)->RasterIO(GF_Read, 0, 0, 24, 16, level.data(), 24, 16, GDT_Float32, 0, 0), CE_None);
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, 24, 16, verdict.data(), 24, 16, GDT_Float32, 0, 0), CE_None);
  int nodata = 0;
  for (std::size_t i = 0; i < level.size(); ++i) {
    EXPECT_EQ(verdict[i], r.layers[0][i].verdict);
    if (std::isnan(r.layers[0][i].level)) {
      EXPECT_TRUE(std::isnan(level[i]));
      ++nodata;
    } else {
      EXPECT_FLOAT_EQ(level[i], r.layers[0][i].level);
    }
  }
  EXPECT_GT(nodata, 0);  // the DEM's hole is in the box
}

TEST(GeoTiff, APlanAsGeoJsonReadsBackInGdalWithItsCrs) {
  test::TempDir dir;
  const double ft = 1200.0 / 3937.0;
  const std::vector<Eigen::Vector3d> path = {{1000 * ft, 2000 * ft, 10 * ft}, {1010 * ft, 2005 * ft, 11 * ft}, {1020 * ft, 2000 * ft, 12 * ft}};
  {
    std::ofstream f(dir.file("plan.geojson"));
    f << path_geojson(path, "EPSG:2903+5103", {{"outcome", "\"SUCCESS\""}, {"path_length_m", "22.4"}}, ft, ft);
  }
  GDALAllRegister();
  std::unique_ptr<GDALDataset> ds(static_cast<GDALDataset*>(
      GDALOpenEx(dir.file("plan.geojson").c_str(), GDAL_OF_VECTOR, nullptr, nullptr, nullptr)));
  ASSERT_TRUE(ds) << CPLGetLastErrorMsg();
  OGRLayer* layer = ds->GetLayer(0);
  ASSERT_TRUE(layer);
  ASSERT_TRUE(layer->GetSpatialRef());
  EXPECT_STREQ(layer->GetSpatialRef()->GetAuthorityCode(nullptr), "2903");
  EXPECT_EQ(layer->GetFeatureCount(), 3);
  std::unique_ptr<OGRFeature> line(layer->GetNextFeature());
  ASSERT_TRUE(line);
  EXPECT_STREQ(line->GetFieldAsString("outcome"), "SUCCESS");
  const OGRLineString* ls = line->GetGeometryRef()->toLineString();
  ASSERT_EQ(ls->getNumPoints(), 3);
  EXPECT_NEAR(ls->getX(1), 1010, 1e-3);  // the file's units (feet), as the CRS says
  EXPECT_NEAR(ls->getY(1), 2005, 1e-3);
  EXPECT_NEAR(ls->getZ(1), 11, 1e-3);
  std::unique_ptr<OGRFeature> start(layer->GetNextFeature());
  EXPECT_STREQ(start->GetFieldAsString("role"), "start");
  EXPECT_EQ(epsg_code("EPSG:26915 (NAD83 / UTM zone 15N)"), "26915");
  EXPECT_EQ(epsg_code("NAD_1983_HARN_Lambert_Conformal_Conic"), "");
}

}  // namespace
}  // namespace muons
