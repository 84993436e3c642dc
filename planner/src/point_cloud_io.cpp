// Map file I/O: our own readers for PCD (pcd_reader.cpp), PLY (ply_reader.cpp), LAS
// (las_reader.cpp) and raw float32 xyz (here). They check every header count against the
// file before reading, and are fuzzed (tests/fuzz); PCL's readers, which crashed on corrupt
// headers under the fuzzer, are no longer used.
#include "muons/point_cloud_io.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sys/stat.h>

#include "geotiff_reader.hpp"
#include "las_reader.hpp"
#include "muons/error.hpp"
#include "pcd_reader.hpp"
#include "ply_reader.hpp"
#include "text_header.hpp"

namespace muons {
namespace {

std::string extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return io::lower(path.substr(dot + 1));
}

std::size_t file_size(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) throw InputError(path, "cannot open file: " + std::string(std::strerror(errno)));
  if (!S_ISREG(st.st_mode)) throw InputError(path, "not a regular file");
  return static_cast<std::size_t>(st.st_size);
}

PointList load_raw(const std::string& path, std::size_t size) {
  if (size == 0) throw InputError(path, "the map is empty: the file has 0 bytes");
  if (size % 12 != 0)
    throw InputError(path, "raw xyz file size " + std::to_string(size) +
                               " bytes is not a multiple of 12 (three float32 per point): truncated?");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  PointList pts(size / 12);
  std::vector<float> buf(size / 4);
  in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::size_t>(in.gcount()) != size) throw InputError(path, "read error");
  for (std::size_t i = 0; i < pts.size(); ++i) pts[i] = Point(buf[3 * i], buf[3 * i + 1], buf[3 * i + 2]);
  return pts;  // Debian's amd64/arm64 are little endian, as the format is.
}

// LoadReport's units ("foot, from the file's CRS") and CRS.
void report_georeference(const Georeference& g, LoadReport& report) {
  const std::string unit = g.horizontal.name + (g.vertical.name != g.horizontal.name ? " (z: " + g.vertical.name + ")" : "");
  report.units = g.unit_source == "assumed" ? "metre, assumed (the file declares no unit)"
                 : g.unit_source == "override" ? unit + ", as the request says"
                                               : unit + ", from the file's " + g.unit_source;
  report.crs = g.crs;
  report.xy_unit_m = g.horizontal.metres;
  report.z_unit_m = g.vertical.metres;
}

}  // namespace

CloudFormat parse_cloud_format(const std::string& name) {
  const std::string n = io::lower(name);
  if (n == "pcd") return CloudFormat::Pcd;
  if (n == "ply") return CloudFormat::Ply;
  if (n == "xyz" || n == "raw" || n == "bin") return CloudFormat::RawXyz;
  if (n == "las" || n == "laz") return CloudFormat::Las;  // LAZ: the reader says why it cannot
  if (n == "tif" || n == "tiff" || n == "geotiff") return CloudFormat::GeoTiff;
  if (n == "auto" || n.empty()) return CloudFormat::Auto;
  throw InputError("format", "unknown map format '" + name + "' (expected pcd, ply, las, xyz or tif)");
}

const char* cloud_format_name(CloudFormat format) {
  switch (format) {
    case CloudFormat::Pcd: return "pcd";
    case CloudFormat::Ply: return "ply";
    case CloudFormat::RawXyz: return "xyz";
    case CloudFormat::Las: return "las";
    case CloudFormat::GeoTiff: return "tif";
    case CloudFormat::Auto: break;
  }
  return "auto";
}

static CloudFormat resolve_format(const std::string& path, CloudFormat format) {
  if (format != CloudFormat::Auto) return format;
  const std::string ext = extension(path);
  if (ext == "pcd") return CloudFormat::Pcd;
  if (ext == "ply") return CloudFormat::Ply;
  if (ext == "xyz" || ext == "raw" || ext == "bin") return CloudFormat::RawXyz;
  if (ext == "las" || ext == "laz") return CloudFormat::Las;
  if (ext == "tif" || ext == "tiff") return CloudFormat::GeoTiff;
  throw InputError(path, "cannot tell the format from the extension '." + ext + "' (use pcd, ply, las, xyz or tif)");
}

double length_unit_metres(const std::string& units, const std::string& field) {
  return parse_length_unit(units, field).metres;
}

LoadedCloud load_point_cloud(const std::string& path, const LoadOptions& options) {
  LoadedCloud out;
  out.report.format = resolve_format(path, options.format);
  out.report.bytes = file_size(path);
  if (options.ground_only && out.report.format != CloudFormat::Las)
    throw InputError("ground_only", "needs a LAS file (its points carry a classification); this is " +
                                        std::string(cloud_format_name(out.report.format)));
  switch (out.report.format) {
    case CloudFormat::Pcd: out.points = read_pcd(path, io::read_file(path)); break;
    case CloudFormat::Ply: out.points = read_ply(path, io::read_file(path)); break;
    case CloudFormat::Las: {
      LasRead las = read_las(path, out.report.bytes, options.ground_only,
                             options.units.empty() ? std::nullopt : std::optional(parse_length_unit(options.units, "units")));
      out.points = std::move(las.points);
      out.origin = las.origin;
      out.report.not_ground_removed = las.not_ground;
      report_georeference(las.georeference, out.report);
      break;
    }
    case CloudFormat::GeoTiff: {
      RasterRead dem = read_geotiff(path, options.units.empty() ? std::nullopt
                                                                : std::optional(parse_length_unit(options.units, "units")));
      out.points = std::move(dem.points);
      out.origin = dem.origin;
      out.report.nodata_cells = dem.nodata;
      report_georeference(dem.georeference, out.report);
      break;
    }
    default: out.points = load_raw(path, out.report.bytes); break;
  }
  const bool declares_units = out.report.format == CloudFormat::Las || out.report.format == CloudFormat::GeoTiff;
  if (!options.units.empty() && !declares_units) {  // formats that declare no unit
    const LengthUnit u = parse_length_unit(options.units, "units");
    for (Point& p : out.points) p *= static_cast<float>(u.metres);
    out.report.units = u.name + ", as the request says";
    out.report.xy_unit_m = out.report.z_unit_m = u.metres;
  }
  out.report.points_in_file = out.points.size() + out.report.not_ground_removed;
  if (out.points.empty()) throw InputError(path, "the map is empty: no points");
  const auto finite = [](const Point& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); };
  const std::size_t bad = std::count_if(out.points.begin(), out.points.end(), [&](const Point& p) { return !finite(p); });
  if (bad > 0) {
    if (options.non_finite == NonFinitePolicy::Reject)
      throw InputError(path, std::to_string(bad) + " of " + std::to_string(out.points.size()) +
                                 " points have non-finite coordinates (NaN or inf); remove them or ask for them to be dropped");
    out.points.erase(std::remove_if(out.points.begin(), out.points.end(), [&](const Point& p) { return !finite(p); }),
                     out.points.end());
    out.report.non_finite_removed = bad;
    if (out.points.empty()) throw InputError(path, "the map is empty: every point has non-finite coordinates");
  }
  return out;
}

void save_point_cloud(const std::string& path, const PointList& points, CloudFormat format) {
  format = resolve_format(path, format);
  if (format == CloudFormat::Las || format == CloudFormat::GeoTiff)
    throw InputError(path, "muons reads LAS and GeoTIFF but writes PCD, PLY or xyz");
  // A temporary file of this writer's own: processes and threads that save the same path at
  // once (simulation clients filling one cache) each rename a whole file into place.
  static std::atomic<unsigned> writes{0};
  const std::string tmp = path + ".tmp." + std::to_string(getpid()) + "." + std::to_string(writes++);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError(path, "cannot write file");
    if (format == CloudFormat::Pcd) {
      out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n"
          << "COUNT 1 1 1\nWIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
          << points.size() << "\nDATA binary\n";
    } else if (format == CloudFormat::Ply) {
      out << "ply\nformat binary_little_endian 1.0\nelement vertex " << points.size()
          << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    }
    std::vector<float> buf(points.size() * 3);
    for (std::size_t i = 0; i < points.size(); ++i)
      for (int a = 0; a < 3; ++a) buf[3 * i + a] = points[i][a];
    out.write(reinterpret_cast<const char*>(buf.data()), static_cast<std::streamsize>(buf.size() * 4));
    if (!out) {
      std::remove(tmp.c_str());
      throw InputError(path, "write failed");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path, "cannot rename temporary file into place");
  }
}

}  // namespace muons
