#pragma once
// What the GeoTIFF reader and writer share of GDAL: only the GTiff driver is registered (an
// uploaded file never reaches another driver), and GDAL's messages go into our errors.
#include <cpl_error.h>
#include <gdal_frmts.h>
#include <gdal_priv.h>

#include <mutex>
#include <string>

namespace muons::gdal {

inline GDALDriver* gtiff_driver() {
  static std::once_flag registered;
  std::call_once(registered, [] { GDALRegister_GTiff(); });
  return GetGDALDriverManager()->GetDriverByName("GTiff");
}

// While alive, GDAL's errors on this thread are kept quiet; last() says what went wrong.
class Quiet {
 public:
  Quiet() { CPLPushErrorHandler(CPLQuietErrorHandler); }
  ~Quiet() { CPLPopErrorHandler(); }
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;
  static std::string last() {
    const std::string m = CPLGetLastErrorMsg();
    return m.empty() ? "" : " (" + m + ")";
  }
};

}  // namespace muons::gdal
