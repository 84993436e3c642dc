// PCD (PCL's point-cloud format, v0.5-0.7): DATA ascii, binary and binary_compressed (LZF,
// fields stored one after another). Our own reader, from PCL's format description: every
// count and size in the header is checked against the file before a byte of data is read.
#include "pcd_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <map>

#include "muons/error.hpp"
#include "text_header.hpp"

namespace muons {
namespace {

struct Field {
  std::string name;
  char type = 'F';  // I, U or F
  std::size_t size = 4, count = 1, offset = 0;  // offset: bytes within a binary point
};

// liblzf's format: a control byte below 32 starts a run of that many + 1 literal bytes;
// otherwise its top 3 bits (7: plus the next byte) + 2 bytes are copied from up to 8 KiB back.
void lzf_decompress(const std::string& path, const uint8_t* in, std::size_t in_len, uint8_t* out, std::size_t out_len) {
  const uint8_t* ip = in;
  const uint8_t* const in_end = in + in_len;
  uint8_t* op = out;
  uint8_t* const out_end = out + out_len;
  const auto corrupt = [&](const char* what) {
    throw InputError(path, std::string("binary_compressed data is corrupt: ") + what + " at compressed byte " +
                               std::to_string(ip - in));
  };
  while (ip < in_end) {
    const unsigned ctrl = *ip++;
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (static_cast<std::size_t>(in_end - ip) < len) corrupt("a literal run past the end of the data");
      if (static_cast<std::size_t>(out_end - op) < len) corrupt("more data than the header's size");
      std::memcpy(op, ip, len);
      op += len;
      ip += len;
    } else {
      std::size_t len = ctrl >> 5;
      if (len == 7) {
        if (ip >= in_end) corrupt("a cut back-reference");
        len += *ip++;
      }
      if (ip >= in_end) corrupt("a cut back-reference");
      const std::size_t back = ((ctrl & 0x1f) << 8) + *ip++ + 1;
      len += 2;
      if (back > static_cast<std::size_t>(op - out)) corrupt("a back-reference before the start");
      if (static_cast<std::size_t>(out_end - op) < len) corrupt("more data than the header's size");
      const uint8_t* ref = op - back;
      for (std::size_t k = 0; k < len; ++k) *op++ = *ref++;  // may overlap: byte by byte
    }
  }
  if (op != out_end)
    throw InputError(path, "binary_compressed data is corrupt: it decompresses to " + std::to_string(op - out) +
                               " bytes, the header says " + std::to_string(out_len));
}

}  // namespace

PointList read_pcd(const std::string& path, const std::string& data) {
  const io::TextHeader h = io::read_text_header(path, data, "data");
  if (!h.complete) throw InputError(path, "not a PCD file: no DATA line in the header");
  std::map<std::string, std::vector<std::string>> kv;
  for (const auto& t : h.lines) kv[io::lower(t[0])] = std::vector<std::string>(t.begin() + 1, t.end());
  for (const char* key : {"fields", "size", "type", "width", "height", "points", "data"})
    if (kv[key].empty()) throw InputError(path, std::string("PCD header has no ") + key + " line");
  const std::size_t width = io::to_count(path, "WIDTH", kv["width"][0], 1u << 31);
  const std::size_t height = io::to_count(path, "HEIGHT", kv["height"][0], 1u << 31);
  const std::size_t points = io::to_count(path, "POINTS", kv["points"][0], 1u << 31);
  if (width * height != points)
    throw InputError(path, "header says POINTS " + std::to_string(points) + " but WIDTH x HEIGHT = " +
                               std::to_string(width * height));
  const auto& names = kv["fields"];
  std::vector<std::string> counts = kv["count"];
  if (counts.empty()) counts.assign(names.size(), "1");
  if (kv["size"].size() != names.size() || kv["type"].size() != names.size() || counts.size() != names.size())
    throw InputError(path, "PCD header has " + std::to_string(names.size()) + " FIELDS but " +
                               std::to_string(kv["size"].size()) + " SIZE, " + std::to_string(kv["type"].size()) +
                               " TYPE and " + std::to_string(counts.size()) + " COUNT entries");
  std::vector<Field> fields(names.size());
  std::size_t point_bytes = 0, values = 0;
  const Field* xyz[3] = {nullptr, nullptr, nullptr};
  for (std::size_t i = 0; i < names.size(); ++i) {
    Field& f = fields[i];
    f.name = names[i];
    f.size = io::to_count(path, "SIZE", kv["size"][i], 8);
    f.count = io::to_count(path, "COUNT", counts[i], 1u << 20);
    const std::string type = io::lower(kv["type"][i]);
    f.type = type.size() == 1 ? static_cast<char>(std::toupper(type[0])) : '?';
    const bool valid = (f.type == 'F' && (f.size == 4 || f.size == 8)) ||
                       ((f.type == 'I' || f.type == 'U') && (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8));
    if (!valid || f.count == 0)
      throw InputError(path, "PCD field '" + f.name + "' has TYPE " + kv["type"][i] + ", SIZE " + kv["size"][i] +
                                 " and COUNT " + counts[i] + ": not a PCD field type");
    f.offset = point_bytes;
    point_bytes += f.size * f.count;
    values += f.count;
    for (int a = 0; a < 3; ++a)
      if (f.name == std::string(1, "xyz"[a])) xyz[a] = &f;
  }
  if (point_bytes > (1u << 20)) throw InputError(path, "a point of " + std::to_string(point_bytes) + " bytes: not a map");
  for (int a = 0; a < 3; ++a) {
    if (!xyz[a]) throw InputError(path, std::string("no '") + "xyz"[a] + "' field in the point data");
    if (xyz[a]->type != 'F' || xyz[a]->count != 1)
      throw InputError(path, std::string("field '") + "xyz"[a] + "' must be float32 or float64, one value per point");
  }
  if (points == 0) throw InputError(path, "the map is empty: the header declares 0 points");
  const std::string format = io::lower(kv["data"][0]);
  const std::size_t have = data.size() - h.bytes;
  const auto* bytes = reinterpret_cast<const uint8_t*>(data.data()) + h.bytes;
  PointList pts;
  if (format == "binary") {
    const std::size_t want = points * point_bytes;
    if (have < want)
      throw InputError(path, "truncated: the header declares " + std::to_string(points) + " points (" +
                                 std::to_string(want) + " bytes) but only " + std::to_string(have) +
                                 " bytes of point data follow");
    if (have > want)
      throw InputError(path, "the header declares " + std::to_string(points) + " points (" + std::to_string(want) +
                                 " bytes) but " + std::to_string(have) + " bytes of point data follow");
    pts.resize(points);
    for (std::size_t i = 0; i < points; ++i)
      for (int a = 0; a < 3; ++a)
        pts[i][a] = static_cast<float>(io::float_at(bytes + i * point_bytes + xyz[a]->offset, xyz[a]->size));
  } else if (format == "binary_compressed") {
    if (have < 8) throw InputError(path, "truncated: binary_compressed data has no size words");
    uint32_t packed = 0, unpacked = 0;
    std::memcpy(&packed, bytes, 4);
    std::memcpy(&unpacked, bytes + 4, 4);
    if (unpacked != points * point_bytes)
      throw InputError(path, "binary_compressed data unpacks to " + std::to_string(unpacked) + " bytes but " +
                                 std::to_string(points) + " points of " + std::to_string(point_bytes) + " bytes need " +
                                 std::to_string(points * point_bytes));
    if (packed > have - 8)
      throw InputError(path, "truncated: " + std::to_string(packed) + " bytes of compressed data declared, " +
                                 std::to_string(have - 8) + " follow");
    // LZF turns two bytes into at most 264: a larger claim is corrupt (and no reason to allocate it).
    if (unpacked > 132.0 * packed + 32)
      throw InputError(path, "binary_compressed data is corrupt: " + std::to_string(packed) +
                                 " bytes cannot unpack to " + std::to_string(unpacked));
    std::vector<uint8_t> raw(unpacked);
    pts.resize(points);
    lzf_decompress(path, bytes + 8, packed, raw.data(), raw.size());
    // Unpacked, each field's values for all points lie together, fields in header order.
    for (int a = 0; a < 3; ++a) {
      const std::size_t base = xyz[a]->offset * points;
      for (std::size_t i = 0; i < points; ++i)
        pts[i][a] = static_cast<float>(io::float_at(raw.data() + base + i * xyz[a]->size, xyz[a]->size));
    }
  } else if (format == "ascii") {
    io::AsciiLines lines(path, data, h.bytes, h.line_count);
    std::vector<std::string> tok;
    pts.reserve(std::min(points, have / 2 + 1));  // a value takes two bytes at least
    // Which axis each token of a line holds (-1: another field's value).
    std::vector<int> axis_of;
    for (const Field& f : fields)
      for (std::size_t c = 0; c < f.count; ++c) {
        int axis = -1;
        for (int a = 0; a < 3; ++a)
          if (&f == xyz[a]) axis = a;
        axis_of.push_back(axis);
      }
    while (lines.next(tok)) {
      if (pts.size() == points)
        throw InputError(path, "the header declares " + std::to_string(points) + " points but line " +
                                   std::to_string(lines.line()) + " holds one more");
      if (tok.size() != values)
        throw InputError(path, "line " + std::to_string(lines.line()) + ": " + std::to_string(tok.size()) +
                                   " values, the header's fields need " + std::to_string(values));
      Point p;
      for (std::size_t k = 0; k < tok.size(); ++k) {  // every value a number, not only x, y, z
        const int a = axis_of[k];
        const double v = lines.number(tok[k], a >= 0 && xyz[a]->size == 4);
        if (a >= 0) p[a] = static_cast<float>(v);
      }
      pts.push_back(p);
    }
    if (pts.size() != points)
      throw InputError(path, "truncated: the header declares " + std::to_string(points) + " points but " +
                                 std::to_string(pts.size()) + " data lines follow");
  } else {
    throw InputError(path, "unknown PCD DATA type '" + kv["data"][0] + "'");
  }
  return pts;
}

}  // namespace muons
