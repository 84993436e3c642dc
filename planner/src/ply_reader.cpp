// PLY (Turk's polygon file format): ascii, binary_little_endian and binary_big_endian. Our own
// reader: the vertex element's x, y, z are read; elements before it are skipped (their lists
// measured), elements after it are not read. Every count is checked against the bytes left.
#include "ply_reader.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>

#include "muons/error.hpp"
#include "text_header.hpp"

namespace muons {
namespace {

struct Type {
  std::size_t size = 0;  // 0: unknown
  char kind = 'f';       // i, u, f
};

Type ply_type(const std::string& t) {
  static const std::map<std::string, Type> types = {
      {"char", {1, 'i'}},   {"int8", {1, 'i'}},    {"uchar", {1, 'u'}},   {"uint8", {1, 'u'}},
      {"short", {2, 'i'}},  {"int16", {2, 'i'}},   {"ushort", {2, 'u'}},  {"uint16", {2, 'u'}},
      {"int", {4, 'i'}},    {"int32", {4, 'i'}},   {"uint", {4, 'u'}},    {"uint32", {4, 'u'}},
      {"float", {4, 'f'}},  {"float32", {4, 'f'}}, {"double", {8, 'f'}},  {"float64", {8, 'f'}}};
  const auto it = types.find(io::lower(t));
  return it == types.end() ? Type{} : it->second;
}

struct Property {
  std::string name;
  bool list = false;
  Type count, value;  // count: the list's length type
};

struct Element {
  std::string name;
  std::size_t count = 0;
  std::vector<Property> props;
};

// Binary data with bounds checks and the file's byte order.
class Cursor {
 public:
  Cursor(const std::string& path, const std::string& data, std::size_t at, bool big_endian)
      : path_(path), data_(data), at_(at), swap_(big_endian) {}
  std::size_t left() const { return data_.size() - at_; }
  double read(const Type& t, const char* what) {
    if (left() < t.size) throw InputError(path_, std::string("truncated: the data ends inside ") + what);
    uint8_t b[8];
    std::memcpy(b, data_.data() + at_, t.size);
    at_ += t.size;
    if (swap_) std::reverse(b, b + t.size);
    switch (t.kind) {
      case 'f': return io::float_at(b, t.size);
      case 'u': {
        uint64_t v = 0;
        for (std::size_t k = 0; k < t.size; ++k) v |= uint64_t(b[k]) << (8 * k);
        return static_cast<double>(v);
      }
      default: {
        uint64_t v = 0;
        for (std::size_t k = 0; k < t.size; ++k) v |= uint64_t(b[k]) << (8 * k);
        const int shift = static_cast<int>(64 - 8 * t.size);
        return static_cast<double>(static_cast<int64_t>(v << shift) >> shift);  // sign-extend
      }
    }
  }
  void skip(std::size_t bytes, const char* what) {
    if (left() < bytes) throw InputError(path_, std::string("truncated: the data ends inside ") + what);
    at_ += bytes;
  }

 private:
  const std::string& path_;
  const std::string& data_;
  std::size_t at_;
  bool swap_;
};

// A list's length, which must be a whole number no larger than what can follow.
std::size_t list_length(const std::string& path, double n, std::size_t limit, const std::string& where) {
  // The limit first: a double beyond size_t's range may not be converted to one.
  if (!(n >= 0) || n > static_cast<double>(limit) || n != std::floor(n))
    throw InputError(path, where + ": list length " + std::to_string(n) + " is not possible here");
  return static_cast<std::size_t>(n);
}

}  // namespace

PointList read_ply(const std::string& path, const std::string& data) {
  const io::TextHeader h = io::read_text_header(path, data, "end_header");
  if (h.lines.empty() || io::lower(h.lines[0][0]) != "ply") throw InputError(path, "not a PLY file: no 'ply' magic line");
  if (!h.complete) throw InputError(path, "PLY header has no end_header line");
  std::string format;
  std::vector<Element> elements;
  for (std::size_t l = 1; l + 1 < h.lines.size(); ++l) {
    const auto& t = h.lines[l];
    const std::string key = io::lower(t[0]);
    if (key == "format" && t.size() >= 2) {
      format = io::lower(t[1]);
    } else if (key == "element") {
      if (t.size() != 3) throw InputError(path, "PLY header: 'element' needs a name and a count");
      elements.push_back({io::lower(t[1]), io::to_count(path, "element " + t[1], t[2], 1u << 31), {}});
    } else if (key == "property") {
      if (elements.empty()) throw InputError(path, "PLY header: a property before any element");
      Property p;
      if (t.size() == 5 && io::lower(t[1]) == "list") {
        p = {t[4], true, ply_type(t[2]), ply_type(t[3])};
        if (p.count.size == 0 || p.value.size == 0 || p.count.kind == 'f')
          throw InputError(path, "PLY property list '" + t[4] + "' has types " + t[2] + " " + t[3] +
                                     ": not a PLY list (an integer length, then a known type)");
      } else if (t.size() == 3) {
        p = {t[2], false, {}, ply_type(t[1])};
        if (p.value.size == 0) throw InputError(path, "unknown PLY property type '" + t[1] + "'");
      } else {
        throw InputError(path, "PLY header: a property line needs a type and a name");
      }
      elements.back().props.push_back(p);
    } else if (key != "comment" && key != "obj_info") {
      throw InputError(path, "PLY header: unknown line '" + t[0] + "'");
    }
  }
  const auto vertex_it = std::find_if(elements.begin(), elements.end(), [](const Element& e) { return e.name == "vertex"; });
  if (vertex_it == elements.end()) throw InputError(path, "PLY header has no 'element vertex' line");
  const Element& vertex = *vertex_it;
  if (vertex.count == 0) throw InputError(path, "the map is empty: the header declares 0 vertices");
  int xyz[3] = {-1, -1, -1};
  for (std::size_t i = 0; i < vertex.props.size(); ++i)
    for (int a = 0; a < 3; ++a)
      if (vertex.props[i].name == std::string(1, "xyz"[a])) xyz[a] = static_cast<int>(i);
  for (int a = 0; a < 3; ++a) {
    if (xyz[a] < 0) throw InputError(path, std::string("no '") + "xyz"[a] + "' field in the point data");
    const Property& p = vertex.props[xyz[a]];
    if (p.list || p.value.kind != 'f')
      throw InputError(path, std::string("field '") + "xyz"[a] + "' must be float32 or float64");
  }
  for (const Element& e : elements)
    if (e.count > 0 && e.props.empty()) throw InputError(path, "PLY element '" + e.name + "' has no properties");

  PointList pts;
  const std::size_t vertices = vertex.count;
  if (format == "binary_little_endian" || format == "binary_big_endian") {
    Cursor c(path, data, h.bytes, format == "binary_big_endian");
    const auto read_instance = [&](const Element& e, double* keep) {
      for (std::size_t k = 0; k < e.props.size(); ++k) {
        const Property& p = e.props[k];
        if (!p.list) {
          const double v = c.read(p.value, e.name.c_str());
          if (keep) keep[k] = v;
          continue;
        }
        const std::size_t n = list_length(path, c.read(p.count, e.name.c_str()), c.left() / p.value.size,
                                          "element " + e.name + ", property " + p.name);
        c.skip(n * p.value.size, e.name.c_str());
      }
    };
    for (auto e = elements.begin(); e != vertex_it; ++e) {
      if (e->count > c.left()) throw InputError(path, "truncated: element " + e->name + " holds more than the file");
      for (std::size_t i = 0; i < e->count; ++i) read_instance(*e, nullptr);
    }
    bool fixed = true;
    std::size_t vertex_bytes = 0;
    for (const Property& p : vertex.props) {
      fixed = fixed && !p.list;
      vertex_bytes += p.list ? p.count.size : p.value.size;
    }
    const std::size_t have = c.left(), want = vertices * vertex_bytes;  // lists: at least their lengths
    const bool only_vertex = std::all_of(elements.begin(), elements.end(),
                                         [&](const Element& e) { return &e == &vertex || e.count == 0; });
    if (have < want)
      throw InputError(path, "truncated: the header declares " + std::to_string(vertices) + " vertices (" +
                                 std::to_string(want) + " bytes) but only " + std::to_string(have) +
                                 " bytes of data follow");
    if (fixed && only_vertex && have > want)
      throw InputError(path, "the header declares " + std::to_string(vertices) + " vertices (" + std::to_string(want) +
                                 " bytes) but " + std::to_string(have) + " bytes of data follow");
    pts.resize(vertices);
    std::vector<double> v(vertex.props.size());
    for (std::size_t i = 0; i < vertices; ++i) {
      read_instance(vertex, v.data());
      pts[i] = Point(static_cast<float>(v[xyz[0]]), static_cast<float>(v[xyz[1]]), static_cast<float>(v[xyz[2]]));
    }
  } else if (format == "ascii") {
    io::AsciiLines lines(path, data, h.bytes, h.line_count);
    std::vector<std::string> tok;
    for (auto e = elements.begin(); e != vertex_it; ++e)  // one line per instance
      for (std::size_t i = 0; i < e->count; ++i)
        if (!lines.next(tok)) throw InputError(path, "truncated: the data ends inside element " + e->name);
    pts.reserve(std::min(vertices, data.size() / 2 + 1));
    while (pts.size() < vertices && lines.next(tok)) {
      double v[3] = {0, 0, 0};
      std::size_t at = 0, done = 0;  // tokens used, properties read; every token read is a number
      for (; done < vertex.props.size() && at < tok.size(); ++done) {
        const Property& p = vertex.props[done];
        if (p.list) {
          const std::size_t n = list_length(path, lines.number(tok[at], false), tok.size() - at - 1,
                                            "line " + std::to_string(lines.line()));
          for (std::size_t k = at + 1; k <= at + n; ++k) lines.number(tok[k], false);
          at += 1 + n;
          continue;
        }
        int axis = -1;
        for (int a = 0; a < 3; ++a)
          if (static_cast<int>(done) == xyz[a]) axis = a;
        const double value = lines.number(tok[at], axis >= 0 && p.value.size == 4);
        if (axis >= 0) v[axis] = value;
        ++at;
      }
      for (std::size_t k = at; k < tok.size(); ++k) lines.number(tok[k], false);  // surplus: numbers still
      if (done != vertex.props.size() || at != tok.size())
        throw InputError(path, "line " + std::to_string(lines.line()) + ": " + std::to_string(tok.size()) +
                                   " values do not match the vertex's " + std::to_string(vertex.props.size()) +
                                   " properties");
      pts.emplace_back(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    }
    if (pts.size() < vertices)
      throw InputError(path, "truncated: the header declares " + std::to_string(vertices) + " vertices but " +
                                 std::to_string(pts.size()) + " were read");
  } else {
    throw InputError(path, "unknown PLY format '" + format + "'");
  }
  return pts;
}

}  // namespace muons
