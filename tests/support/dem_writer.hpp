#pragma once
// A DEM GeoTIFF written by GDAL for tests: a tilted plane with a round nodata hole.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

namespace muons::test {

struct Dem {
  double x0 = 431000.0, y0 = 4512040.0, cell = 0.5;  // north-west corner (m or ft)
  int w = 60, h = 40;
  double nodata = -9999;
  std::string crs = "EPSG:26915";
  double height(int i, int j) const { return 200.0 + 0.05 * i - 0.02 * j; }
  bool hole(int i, int j) const { return std::hypot(i - 30, j - 20) < 4; }
};

inline void write_dem(const std::string& path, const Dem& d) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  std::unique_ptr<GDALDataset> ds(drv->Create(path.c_str(), d.w, d.h, 1, GDT_Float32, nullptr));
  ASSERT_TRUE(ds);
  double gt[6] = {d.x0, d.cell, 0, d.y0, 0, -d.cell};
  ds->SetGeoTransform(gt);
  if (!d.crs.empty()) {
    OGRSpatialReference srs;
    ASSERT_EQ(srs.SetFromUserInput(d.crs.c_str()), OGRERR_NONE);
    ds->SetSpatialRef(&srs);
  }
  std::vector<float> z(static_cast<std::size_t>(d.w) * d.h);
  for (int j = 0; j < d.h; ++j)
    for (int i = 0; i < d.w; ++i) z[j * d.w + i] = d.hole(i, j) ? static_cast<float>(d.nodata) : static_cast<float>(d.height(i, j));
  GDALRasterBand* b = ds->GetRasterBand(1);
  b->SetNoDataValue(d.nodata);
  ASSERT_EQ(b->RasterIO(GF_Write, 0, 0, d.w, d.h, z.data(), d.w, d.h, GDT_Float32, 0, 0), CE_None);
}

}  // namespace muons::test
