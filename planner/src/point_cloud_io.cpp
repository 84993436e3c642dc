// Map file I/O. PCL's readers do the parsing; our own header checks catch what they let
// through (a header that promises more points than the file holds, or fewer).
#include "muons/point_cloud_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <sys/stat.h>

#include "las_reader.hpp"
#include "muons/error.hpp"

namespace muons {
namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string extension(const std::string& path) {
  const auto slash = path.find_last_of('/');
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return lower(path.substr(dot + 1));
}

std::size_t file_size(const std::string& path) {
  struct stat st {};
  if (stat(path.c_str(), &st) != 0) throw InputError(path, "cannot open file: " + std::string(std::strerror(errno)));
  if (!S_ISREG(st.st_mode)) throw InputError(path, "not a regular file");
  return static_cast<std::size_t>(st.st_size);
}

void silence_pcl() {
  static const bool once = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  (void)once;
}

// Reads header lines (up to and including the line starting with `last_key`).
struct TextHeader {
  std::vector<std::vector<std::string>> lines;  // tokenized, comments dropped
  std::size_t bytes = 0;                        // header length including the last newline
  bool complete = false;
};

TextHeader read_text_header(const std::string& path, const std::string& last_key, std::size_t max_bytes = 65536) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  TextHeader h;
  std::string line;
  while (h.bytes < max_bytes && std::getline(in, line)) {
    h.bytes += line.size() + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ss(line);
    std::vector<std::string> tok;
    for (std::string t; ss >> t;) tok.push_back(t);
    if (tok.empty() || tok[0][0] == '#') continue;
    h.lines.push_back(tok);
    if (lower(tok[0]) == last_key) {
      h.complete = true;
      break;
    }
  }
  return h;
}

std::size_t to_count(const std::string& path, const std::string& key, const std::string& v) {
  try {
    std::size_t used = 0;
    const long long n = std::stoll(v, &used);
    if (used != v.size() || n < 0) throw std::invalid_argument(v);
    return static_cast<std::size_t>(n);
  } catch (const std::exception&) {
    throw InputError(path, "header field " + key + " is not a non-negative integer: '" + v + "'");
  }
}

// ASCII point data after a header of header_bytes: every token of the first max_lines
// non-empty lines must be a number (PCL's readers turn "abc.0158" into a value silently).
// Returns the number of non-empty lines (all of them, for the header's count).
std::size_t check_ascii_numbers(const std::string& path, std::size_t header_bytes, std::size_t max_lines) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  std::size_t line_no = 0;  // in the file, for the message
  for (std::size_t i = 0; i < header_bytes; ++i) line_no += in.get() == '\n';
  std::size_t lines = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    if (++lines > max_lines) continue;
    std::istringstream ss(line);
    for (std::string tok; ss >> tok;) {
      char* end = nullptr;
      std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0')
        throw InputError(path, "line " + std::to_string(line_no) + ": '" + tok + "' is not a number");
    }
  }
  return lines;
}

// Copies x, y, z out of a PCLPointCloud2 (float32 or float64 fields).
PointList extract_xyz(const std::string& path, const pcl::PCLPointCloud2& cloud) {
  const pcl::PCLPointField* f[3] = {nullptr, nullptr, nullptr};
  for (const auto& field : cloud.fields) {
    if (field.name == "x") f[0] = &field;
    if (field.name == "y") f[1] = &field;
    if (field.name == "z") f[2] = &field;
  }
  for (int a = 0; a < 3; ++a) {
    if (!f[a]) throw InputError(path, std::string("no '") + "xyz"[a] + "' field in the point data");
    if (f[a]->datatype != pcl::PCLPointField::FLOAT32 && f[a]->datatype != pcl::PCLPointField::FLOAT64)
      throw InputError(path, std::string("field '") + "xyz"[a] + "' must be float32 or float64");
  }
  const std::size_t n = static_cast<std::size_t>(cloud.width) * cloud.height;
  if (cloud.data.size() < n * cloud.point_step) throw InputError(path, "point data shorter than its header declares");
  PointList pts(n);
  for (std::size_t i = 0; i < n; ++i) {
    const uint8_t* base = cloud.data.data() + i * cloud.point_step;
    for (int a = 0; a < 3; ++a) {
      if (f[a]->datatype == pcl::PCLPointField::FLOAT32) {
        float v;
        std::memcpy(&v, base + f[a]->offset, 4);
        pts[i][a] = v;
      } else {
        double v;
        std::memcpy(&v, base + f[a]->offset, 8);
        pts[i][a] = static_cast<float>(v);
      }
    }
  }
  return pts;
}

PointList load_pcd(const std::string& path, std::size_t size) {
  const TextHeader h = read_text_header(path, "data");
  if (!h.complete) throw InputError(path, "not a PCD file: no DATA line in the header");
  std::map<std::string, std::vector<std::string>> kv;
  for (const auto& t : h.lines) kv[lower(t[0])] = std::vector<std::string>(t.begin() + 1, t.end());
  for (const char* key : {"fields", "size", "width", "height", "points", "data"})
    if (kv[key].empty()) throw InputError(path, std::string("PCD header has no ") + key + " line");
  const std::size_t width = to_count(path, "WIDTH", kv["width"][0]);
  const std::size_t height = to_count(path, "HEIGHT", kv["height"][0]);
  const std::size_t points = to_count(path, "POINTS", kv["points"][0]);
  if (width * height != points)
    throw InputError(path, "header says POINTS " + std::to_string(points) + " but WIDTH x HEIGHT = " +
                               std::to_string(width * height));
  const auto& sizes = kv["size"];
  std::vector<std::string> counts = kv["count"];
  if (counts.empty()) counts.assign(sizes.size(), "1");
  if (sizes.size() != kv["fields"].size() || counts.size() != sizes.size())
    throw InputError(path, "PCD header has " + std::to_string(kv["fields"].size()) + " FIELDS but " +
                               std::to_string(sizes.size()) + " SIZE and " + std::to_string(counts.size()) +
                               " COUNT entries");
  std::size_t point_bytes = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i)
    point_bytes += to_count(path, "SIZE", sizes[i]) * to_count(path, "COUNT", counts[i]);
  const std::string data = lower(kv["data"][0]);
  if (points == 0) throw InputError(path, "the map is empty: the header declares 0 points");
  if (data == "binary") {
    const std::size_t have = size - h.bytes, want = points * point_bytes;
    if (have < want)
      throw InputError(path, "truncated: the header declares " + std::to_string(points) + " points (" +
                                 std::to_string(want) + " bytes) but only " + std::to_string(have) +
                                 " bytes of point data follow");
    if (have > want)
      throw InputError(path, "the header declares " + std::to_string(points) + " points (" + std::to_string(want) +
                                 " bytes) but " + std::to_string(have) + " bytes of point data follow");
  } else if (data == "ascii") {
    const std::size_t lines = check_ascii_numbers(path, h.bytes, points);
    if (lines != points)
      throw InputError(path, (lines < points ? std::string("truncated: ") : std::string()) + "the header declares " +
                                 std::to_string(points) + " points but " + std::to_string(lines) +
                                 " data lines follow");
  } else if (data != "binary_compressed") {
    throw InputError(path, "unknown PCD DATA type '" + kv["data"][0] + "'");
  }
  pcl::PCLPointCloud2 cloud;
  pcl::PCDReader reader;
  if (reader.read(path, cloud) < 0) throw InputError(path, "PCL could not parse the PCD data (corrupt file)");
  if (static_cast<std::size_t>(cloud.width) * cloud.height != points)
    throw InputError(path, "the header declares " + std::to_string(points) + " points but " +
                               std::to_string(std::size_t(cloud.width) * cloud.height) + " were read");
  return extract_xyz(path, cloud);
}

std::size_t ply_type_size(const std::string& t) {
  static const std::map<std::string, std::size_t> sizes = {
      {"char", 1},  {"uchar", 1},  {"int8", 1},  {"uint8", 1},   {"short", 2},   {"ushort", 2},  {"int16", 2},
      {"uint16", 2}, {"int", 4},   {"uint", 4},  {"int32", 4},   {"uint32", 4},  {"float", 4},   {"float32", 4},
      {"double", 8}, {"float64", 8}};
  auto it = sizes.find(t);
  return it == sizes.end() ? 0 : it->second;
}

PointList load_ply(const std::string& path, std::size_t size) {
  const TextHeader h = read_text_header(path, "end_header");
  if (h.lines.empty() || lower(h.lines[0][0]) != "ply") throw InputError(path, "not a PLY file: no 'ply' magic line");
  if (!h.complete) throw InputError(path, "PLY header has no end_header line");
  std::string format;
  std::size_t vertices = 0, vertex_bytes = 0;
  bool have_vertex = false, only_vertex = true, fixed_size = true;
  std::string element;
  for (const auto& t : h.lines) {
    const std::string key = lower(t[0]);
    if (key == "format" && t.size() > 1) format = lower(t[1]);
    if (key == "element" && t.size() > 2) {
      element = lower(t[1]);
      if (element == "vertex") {
        have_vertex = true;
        vertices = to_count(path, "element vertex", t[2]);
      } else if (to_count(path, "element " + element, t[2]) > 0) {
        only_vertex = false;
      }
    }
    if (key == "property" && element == "vertex") {
      if (t.size() > 1 && lower(t[1]) == "list") fixed_size = false;
      else if (t.size() > 2) {
        const std::size_t s = ply_type_size(lower(t[1]));
        if (s == 0) throw InputError(path, "unknown PLY property type '" + t[1] + "'");
        vertex_bytes += s;
      }
    }
  }
  if (!have_vertex) throw InputError(path, "PLY header has no 'element vertex' line");
  if (vertices == 0) throw InputError(path, "the map is empty: the header declares 0 vertices");
  if (format == "binary_little_endian" || format == "binary_big_endian") {
    const std::size_t have = size - h.bytes, want = vertices * vertex_bytes;
    if (fixed_size && have < want)
      throw InputError(path, "truncated: the header declares " + std::to_string(vertices) + " vertices (" +
                                 std::to_string(want) + " bytes) but only " + std::to_string(have) +
                                 " bytes of data follow");
    if (fixed_size && only_vertex && have > want)
      throw InputError(path, "the header declares " + std::to_string(vertices) + " vertices (" + std::to_string(want) +
                                 " bytes) but " + std::to_string(have) + " bytes of data follow");
  } else if (format == "ascii") {
    check_ascii_numbers(path, h.bytes, vertices);  // vertex lines; faces (if any) follow
  } else {
    throw InputError(path, "unknown PLY format '" + format + "'");
  }
  pcl::PCLPointCloud2 cloud;
  pcl::PLYReader reader;
  if (reader.read(path, cloud) < 0) throw InputError(path, "PCL could not parse the PLY data (corrupt or truncated file)");
  const std::size_t got = static_cast<std::size_t>(cloud.width) * cloud.height;
  if (got != vertices)
    throw InputError(path, (got < vertices ? std::string("truncated: ") : std::string()) + "the header declares " +
                               std::to_string(vertices) + " vertices but " + std::to_string(got) + " were read");
  return extract_xyz(path, cloud);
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

}  // namespace

CloudFormat parse_cloud_format(const std::string& name) {
  const std::string n = lower(name);
  if (n == "pcd") return CloudFormat::Pcd;
  if (n == "ply") return CloudFormat::Ply;
  if (n == "xyz" || n == "raw" || n == "bin") return CloudFormat::RawXyz;
  if (n == "las" || n == "laz") return CloudFormat::Las;  // LAZ: the reader says why it cannot
  if (n == "auto" || n.empty()) return CloudFormat::Auto;
  throw InputError("format", "unknown point-cloud format '" + name + "' (expected pcd, ply, las or xyz)");
}

const char* cloud_format_name(CloudFormat format) {
  switch (format) {
    case CloudFormat::Pcd: return "pcd";
    case CloudFormat::Ply: return "ply";
    case CloudFormat::RawXyz: return "xyz";
    case CloudFormat::Las: return "las";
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
  throw InputError(path, "cannot tell the format from the extension '." + ext + "' (use pcd, ply, las or xyz)");
}

LoadedCloud load_point_cloud(const std::string& path, const LoadOptions& options) {
  silence_pcl();
  LoadedCloud out;
  out.report.format = resolve_format(path, options.format);
  out.report.bytes = file_size(path);
  if (options.ground_only && out.report.format != CloudFormat::Las)
    throw InputError("ground_only", "needs a LAS file (its points carry a classification); this is " +
                                        std::string(cloud_format_name(out.report.format)));
  switch (out.report.format) {
    case CloudFormat::Pcd: out.points = load_pcd(path, out.report.bytes); break;
    case CloudFormat::Ply: out.points = load_ply(path, out.report.bytes); break;
    case CloudFormat::Las: {
      LasRead las = read_las(path, out.report.bytes, options.ground_only);
      out.points = std::move(las.points);
      out.origin = las.origin;
      out.report.not_ground_removed = las.not_ground;
      break;
    }
    default: out.points = load_raw(path, out.report.bytes); break;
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
  if (format == CloudFormat::Las) throw InputError(path, "muons reads LAS but writes PCD, PLY or xyz");
  const std::string tmp = path + ".tmp";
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
    if (!out) throw InputError(path, "write failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw InputError(path, "cannot rename temporary file into place");
}

}  // namespace muons
