#pragma once
// Writes small LAS files for tests: LAS 1.2 (point formats 0-3) or 1.4 (formats 6-8), no
// VLRs, scale 1 mm. `points` are relative to the header's `offset` (the file's coordinates are
// points + offset, e.g. UTM); point i is classified classes[i] (default: all ground, 2).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "muons/geometry.hpp"

namespace muons::test {

inline void write_las(const std::string& path, const PointList& points, int format, std::array<double, 3> offset,
                      const std::vector<uint8_t>& classes = {}) {
  static const int kLength[11] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  const bool v14 = format >= 6;
  const std::size_t header = v14 ? 375 : 227, record = kLength[format];
  std::vector<char> b(header + points.size() * record, 0);
  const auto put = [&](std::size_t at, auto v) { std::memcpy(b.data() + at, &v, sizeof v); };
  std::memcpy(b.data(), "LASF", 4);
  b[24] = 1;
  b[25] = v14 ? 4 : 2;
  put(94, static_cast<uint16_t>(header));
  put(96, static_cast<uint32_t>(header));
  put(100, uint32_t{0});
  b[104] = static_cast<char>(format);
  put(105, static_cast<uint16_t>(record));
  put(107, static_cast<uint32_t>(v14 ? 0 : points.size()));
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (const Point& p : points)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a] + offset[a]), hi[a] = std::max(hi[a], p[a] + offset[a]);
  for (int a = 0; a < 3; ++a) {
    put(131 + 8 * a, 0.001);
    put(155 + 8 * a, offset[a]);
    put(179 + 16 * a, hi[a]);
    put(187 + 16 * a, lo[a]);
  }
  if (v14) put(247, static_cast<uint64_t>(points.size()));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::size_t r = header + i * record;
    for (int a = 0; a < 3; ++a)
      put(r + 4 * a, static_cast<int32_t>(std::lround(points[i][a] / 0.001)));
    b[r + (format <= 5 ? 15 : 16)] = static_cast<char>(i < classes.size() ? classes[i] : 2);
  }
  std::ofstream(path, std::ios::binary).write(b.data(), static_cast<std::streamsize>(b.size()));
}

}  // namespace muons::test
