#include "las_reader.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <vector>

#include "muons/error.hpp"

namespace muons {
namespace {

// Byte offsets in the public header block (all versions share the first 227 bytes).
constexpr std::size_t kHeaderSize = 94, kPointOffset = 96, kVlrCount = 100, kFormat = 104, kRecordLength = 105,
                      kLegacyCount = 107, kScale = 131, kOffset = 155, kCount14 = 247;
constexpr std::size_t kVlrHeader = 54;  // reserved, user id, record id, length after header, description

// Minimum record length of each point data format (LAS 1.4 R15, section 2.6).
constexpr int kFormatLength[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

template <typename T>
T get(const std::vector<char>& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);  // LAS is little endian, as Debian's amd64/arm64 are
  return v;
}

constexpr double kFoot = 0.3048, kUsFoot = 1200.0 / 3937.0;

std::string lower(std::string v) {
  for (char& c : v) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return v;
}

}  // namespace

std::optional<LengthUnit> known_unit(const std::string& name) {
  const std::string n = lower(name);
  if (n == "metre" || n == "meter" || n == "m" || n == "metres" || n == "meters") return LengthUnit{"metre", 1.0};
  if (n == "foot" || n == "ft" || n == "international foot" || n == "foot (international)") return LengthUnit{"foot", kFoot};
  if (n == "us survey foot" || n == "foot_us" || n == "us-ft" || n == "us-foot" || n == "us_survey_foot" ||
      n == "foot us" || n == "u.s. survey foot")
    return LengthUnit{"US survey foot", kUsFoot};
  return std::nullopt;
}

Eigen::Vector3d local_origin(const Eigen::Vector3d& p) {
  constexpr double kLargeCoordinate = 1e4;  // m
  Eigen::Vector3d o = Eigen::Vector3d::Zero();
  for (int a = 0; a < 2; ++a)
    if (std::abs(p[a]) > kLargeCoordinate) o[a] = 1000.0 * std::floor(p[a] / 1000.0);
  return o;
}

namespace {

// EPSG unit codes of the GeoTIFF keys.
std::optional<LengthUnit> epsg_unit(int code) {
  switch (code) {
    case 9001: return LengthUnit{"metre", 1.0};
    case 9002: return LengthUnit{"foot", kFoot};
    case 9003: return LengthUnit{"US survey foot", kUsFoot};
  }
  return std::nullopt;
}

// OGC WKT (1 or 2): the node `keyword[...]`, found anywhere, as text; empty when absent.
std::string wkt_node(const std::string& wkt, std::initializer_list<const char*> keywords) {
  for (const char* kw : keywords) {
    const std::string k = std::string(kw) + "[";
    for (std::size_t at = wkt.find(k); at != std::string::npos; at = wkt.find(k, at + 1)) {
      if (at > 0 && (std::isalnum(static_cast<unsigned char>(wkt[at - 1])) || wkt[at - 1] == '_')) continue;
      int depth = 0;
      bool quoted = false;
      for (std::size_t i = at + k.size() - 1; i < wkt.size(); ++i) {
        if (wkt[i] == '"') quoted = !quoted;
        if (quoted) continue;
        if (wkt[i] == '[' || wkt[i] == '(') ++depth;
        if ((wkt[i] == ']' || wkt[i] == ')') && --depth == 0) return wkt.substr(at, i + 1 - at);
      }
    }
  }
  return {};
}

// The children of a WKT node at its first level: (keyword, text) pairs.
std::vector<std::pair<std::string, std::string>> wkt_children(const std::string& node) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::size_t open = node.find_first_of("[(");
  int depth = 0;
  bool quoted = false;
  std::size_t start = std::string::npos;
  for (std::size_t i = open; i < node.size(); ++i) {
    const char c = node[i];
    if (c == '"') quoted = !quoted;
    if (quoted) continue;
    if (c == '[' || c == '(') {
      if (++depth == 2) {
        std::size_t b = i;
        while (b > open + 1 && (std::isalnum(static_cast<unsigned char>(node[b - 1])) || node[b - 1] == '_')) --b;
        start = b;
      }
    } else if (c == ']' || c == ')') {
      if (depth-- == 2 && start != std::string::npos) {
        const std::string text = node.substr(start, i + 1 - start);
        out.emplace_back(text.substr(0, text.find_first_of("[(")), text);
        start = std::string::npos;
      }
    }
  }
  return out;
}

// The first quoted string of a node, and the number after it.
std::pair<std::string, double> wkt_name_and_number(const std::string& node) {
  const std::size_t q0 = node.find('"'), q1 = q0 == std::string::npos ? q0 : node.find('"', q0 + 1);
  if (q1 == std::string::npos) return {"", 0};
  const std::size_t comma = node.find(',', q1);
  double v = 0;
  if (comma != std::string::npos) v = std::strtod(node.c_str() + comma + 1, nullptr);
  return {node.substr(q0 + 1, q1 - q0 - 1), v};
}

// A node's own unit (UNIT or LENGTHUNIT among its children).
std::optional<LengthUnit> wkt_unit(const std::string& node) {
  for (const auto& [kw, text] : wkt_children(node))
    if (kw == "UNIT" || kw == "LENGTHUNIT") {
      const auto [name, factor] = wkt_name_and_number(text);
      if (auto k = known_unit(name)) return k;
      if (factor > 0 && std::isfinite(factor)) return LengthUnit{name, factor};
    }
  return std::nullopt;
}

std::string wkt_crs_name(const std::string& node) {
  std::string name = wkt_name_and_number(node).first, code;
  for (const auto& [kw, text] : wkt_children(node))
    if (kw == "AUTHORITY" || kw == "ID") {
      const std::size_t q = text.find('"', text.find('"', text.find('"') + 1) + 1);  // after the authority's name
      const std::string auth = wkt_name_and_number(text).first;
      std::string number = q == std::string::npos ? "" : text.substr(q + 1);
      number = number.substr(0, number.find('"'));
      if (number.empty()) {  // WKT2: ID["EPSG",26915]
        const std::size_t comma = text.find(',');
        number = comma == std::string::npos ? "" : std::to_string(std::atol(text.c_str() + comma + 1));
      }
      code = auth + ":" + number;
    }
  return code.empty() ? name : code + " (" + name + ")";
}

// The georeference from the GeoTIFF keys (record 34735) or, without them, the WKT (2112).
Georeference georeference(const std::string& path, const std::vector<uint16_t>& keys, const std::string& wkt) {
  Georeference g;
  if (keys.size() >= 4) {
    std::optional<LengthUnit> h, v;
    int model = 0, pcs = 0, vcs = 0;
    const std::size_t n = std::min<std::size_t>(keys[3], (keys.size() - 4) / 4);
    for (std::size_t k = 0; k < n; ++k) {
      const uint16_t id = keys[4 + 4 * k], location = keys[5 + 4 * k], value = keys[7 + 4 * k];
      if (location != 0) continue;  // values held elsewhere (doubles, ASCII): not units
      const auto unit = [&]() -> LengthUnit {
        if (auto u = epsg_unit(value)) return *u;
        throw InputError(path, "its GeoTIFF keys give linear unit EPSG:" + std::to_string(value) +
                                   ", which muons does not know (metre 9001, foot 9002, US survey foot 9003); "
                                   "give the unit instead (upload units, --units)");
      };
      if (id == 1024) model = value;
      if (id == 3072) pcs = value;
      if (id == 4096) vcs = value;
      if (id == 3076) h = unit();
      if (id == 4099) v = unit();
    }
    if (model == 2)
      throw InputError(path, "its coordinates are geographic (degrees; GeoTIFF key GTModelType = 2): reproject it to a "
                             "projected system in metres or feet first, e.g. `pdal translate in.las out.las "
                             "reprojection --filters.reprojection.out_srs=EPSG:32633`");
    if (pcs > 0 && pcs != 32767) g.crs = "EPSG:" + std::to_string(pcs) + (vcs > 0 && vcs != 32767 ? "+" + std::to_string(vcs) : "");
    if (h) {
      g.horizontal = *h;
      g.vertical = v ? *v : *h;
      g.unit_source = "GeoTIFF keys";
    }
  }
  if (!wkt.empty()) {
    const std::string projected = wkt_node(wkt, {"PROJCS", "PROJCRS", "PROJECTEDCRS"});
    const std::string vertical = wkt_node(wkt, {"VERT_CS", "VERTCRS", "VERTICALCRS"});
    if (projected.empty() && !wkt_node(wkt, {"GEOGCS", "GEOGCRS", "GEOGRAPHICCRS"}).empty() && g.unit_source == "assumed")
      throw InputError(path, "its coordinates are geographic (degrees; its WKT is a GEOGCS): reproject it to a projected "
                             "system in metres or feet first");
    if (!projected.empty() && g.crs.empty()) g.crs = wkt_crs_name(projected);
    if (g.unit_source == "assumed") {
      if (auto h = projected.empty() ? std::nullopt : wkt_unit(projected)) {
        g.horizontal = *h;
        const auto v = vertical.empty() ? std::nullopt : wkt_unit(vertical);
        g.vertical = v ? *v : *h;
        g.unit_source = "WKT";
      }
    }
  }
  return g;
}

}  // namespace

LengthUnit parse_length_unit(const std::string& name, const std::string& field) {
  if (auto u = known_unit(name)) return *u;
  throw InputError(field, "must be metre (m), foot (ft) or us-foot (us-ft), got '" + name + "'");
}

LasRead read_las(const std::string& path, std::size_t size, bool ground_only, const std::optional<LengthUnit>& units) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open file");
  std::vector<char> head(std::min<std::size_t>(size, 375));
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  if (head.size() < 4 || std::memcmp(head.data(), "LASF", 4) != 0)
    throw InputError(path, "not a LAS file: it does not start with 'LASF'");
  if (head.size() < 227) throw InputError(path, "truncated: a LAS header has at least 227 bytes, the file " + std::to_string(size));
  const int major = static_cast<uint8_t>(head[24]), minor = static_cast<uint8_t>(head[25]);
  const std::string version = std::to_string(major) + "." + std::to_string(minor);
  if (major != 1 || minor > 4) throw InputError(path, "LAS version " + version + " is not supported (1.0 to 1.4 are)");
  const std::size_t header_size = get<uint16_t>(head, kHeaderSize);
  const std::size_t need = minor <= 2 ? 227 : minor == 3 ? 235 : 375;
  if (header_size < need || header_size > size)
    throw InputError(path, "LAS " + version + " header size " + std::to_string(header_size) + " is invalid (at least " +
                               std::to_string(need) + " bytes, within the file's " + std::to_string(size) + ")");
  const uint8_t format_byte = static_cast<uint8_t>(head[kFormat]);
  if (format_byte & 0xC0)  // LASzip marks compressed data with the top bits of the format id
    throw InputError(path, "LAZ (compressed LAS) cannot be read: Debian ships no LASzip library; decompress it "
                           "first, e.g. `pdal translate in.laz out.las` or `laszip -i in.laz -o out.las`");
  const int format = format_byte;
  if (format > 10) throw InputError(path, "LAS point data format " + std::to_string(format) + " is not defined (0 to 10 are)");
  const std::size_t record = get<uint16_t>(head, kRecordLength);
  if (record < static_cast<std::size_t>(kFormatLength[format]))
    throw InputError(path, "point record length " + std::to_string(record) + " is shorter than point data format " +
                               std::to_string(format) + " needs (" + std::to_string(kFormatLength[format]) + " bytes)");
  const std::size_t data_at = get<uint32_t>(head, kPointOffset);
  if (data_at < header_size || data_at > size)
    throw InputError(path, "offset to point data " + std::to_string(data_at) + " lies outside the file (header " +
                               std::to_string(header_size) + " bytes, file " + std::to_string(size) + ")");
  uint64_t count = get<uint32_t>(head, kLegacyCount);
  if (minor == 4 && get<uint64_t>(head, kCount14) != 0) count = get<uint64_t>(head, kCount14);

  // The variable-length records sit between the header and the point data; walking them
  // catches a VLR count the file does not hold.
  const uint32_t vlrs = get<uint32_t>(head, kVlrCount);
  std::size_t at = header_size;
  std::vector<uint16_t> geokeys;  // the GeoKeyDirectoryTag record
  std::string wkt;                // an OGC WKT record
  for (uint32_t i = 0; i < vlrs; ++i) {
    std::vector<char> vh(kVlrHeader);
    in.seekg(static_cast<std::streamoff>(at));
    if (at + kVlrHeader > data_at || !in.read(vh.data(), kVlrHeader))
      throw InputError(path, "the header declares " + std::to_string(vlrs) + " variable-length records but record " +
                                 std::to_string(i + 1) + " would overrun the point data at byte " + std::to_string(data_at));
    const std::size_t length = get<uint16_t>(vh, 20);  // record length after the header
    at += kVlrHeader + length;
    if (at > data_at)
      throw InputError(path, "variable-length record " + std::to_string(i + 1) + " of " + std::to_string(vlrs) +
                                 " ends at byte " + std::to_string(at) + ", past the point data at byte " + std::to_string(data_at));
    const std::string user(vh.data() + 2, strnlen(vh.data() + 2, 16));
    const uint16_t id = get<uint16_t>(vh, 18);
    if ((user == "LASF_Projection" && id == 34735 && geokeys.empty()) || ((user == "LASF_Projection" || user == "liblas") && id == 2112 && wkt.empty())) {
      std::vector<char> body(length);
      if (!in.read(body.data(), static_cast<std::streamsize>(length))) throw InputError(path, "read error in a variable-length record");
      if (id == 34735) {
        geokeys.resize(length / 2);
        std::memcpy(geokeys.data(), body.data(), geokeys.size() * 2);
      } else {
        wkt.assign(body.data(), strnlen(body.data(), length));
      }
    }
  }

  if (count == 0) throw InputError(path, "the map is empty: the LAS header declares 0 points");
  Georeference geo;
  if (units) {
    geo.horizontal = geo.vertical = *units;
    geo.unit_source = "override";
  } else {
    geo = georeference(path, geokeys, wkt);
  }
  const std::size_t have = size - data_at;
  if (count > have / record)
    throw InputError(path, "truncated: the header declares " + std::to_string(count) + " points of " + std::to_string(record) +
                               " bytes but only " + std::to_string(have) + " bytes of point data follow");
  double scale[3], offset[3];
  for (int a = 0; a < 3; ++a) {
    scale[a] = get<double>(head, kScale + 8 * a);
    offset[a] = get<double>(head, kOffset + 8 * a);
    if (!std::isfinite(scale[a]) || scale[a] == 0 || !std::isfinite(offset[a]))
      throw InputError(path, std::string("LAS ") + "xyz"[a] + " scale factor and offset must be finite and the scale non-zero");
  }
  // Classification: the low five bits of byte 15 in formats 0-5, all of byte 16 in 6-10.
  const std::size_t class_at = format <= 5 ? 15 : 16;
  const uint8_t class_mask = format <= 5 ? 0x1F : 0xFF;

  LasRead out;
  out.georeference = geo;
  out.points_in_file = count;
  out.points.reserve(count);
  in.seekg(static_cast<std::streamoff>(data_at));
  constexpr std::size_t kChunk = 65536;
  bool have_origin = false;
  std::vector<char> buf;
  for (uint64_t done = 0; done < count;) {
    const std::size_t n = static_cast<std::size_t>(std::min<uint64_t>(kChunk, count - done));
    buf.resize(n * record);
    if (!in.read(buf.data(), static_cast<std::streamsize>(buf.size()))) throw InputError(path, "read error in the point data");
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t r = i * record;
      if (ground_only && (static_cast<uint8_t>(buf[r + class_at]) & class_mask) != 2) {
        ++out.not_ground;
        continue;
      }
      const double h = geo.horizontal.metres, v = geo.vertical.metres;
      const Eigen::Vector3d p((get<int32_t>(buf, r) * scale[0] + offset[0]) * h, (get<int32_t>(buf, r + 4) * scale[1] + offset[1]) * h,
                              (get<int32_t>(buf, r + 8) * scale[2] + offset[2]) * v);
      if (!have_origin) {
        out.origin = local_origin(p);
        have_origin = true;
      }
      out.points.emplace_back((p - out.origin).cast<float>());
    }
    done += n;
  }
  if (out.points.empty())
    throw InputError(path, "the map is empty: none of the " + std::to_string(count) +
                               " points is classified ground (class 2); upload without ground_only");
  return out;
}

}  // namespace muons
