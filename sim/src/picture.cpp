#include "picture.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "muons/error.hpp"

namespace muons::sim {
namespace {

void put_u32(std::string& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out += static_cast<char>((v >> s) & 0xff);
}

void chunk(std::ofstream& f, const char* type, const std::string& data) {
  std::string c;
  put_u32(c, static_cast<uint32_t>(data.size()));
  c += type;
  c += data;
  const uint32_t crc = crc32(0, reinterpret_cast<const Bytef*>(c.data() + 4), static_cast<uInt>(c.size() - 4));
  put_u32(c, crc);
  f.write(c.data(), static_cast<std::streamsize>(c.size()));
}

}  // namespace

void write_png(const std::string& path, int w, int h, const std::vector<uint8_t>& rgb) {
  std::string raw;
  raw.reserve(static_cast<std::size_t>(h) * (3 * w + 1));
  for (int y = 0; y < h; ++y) {
    raw += '\0';  // filter: none
    raw.append(reinterpret_cast<const char*>(rgb.data()) + static_cast<std::size_t>(y) * 3 * w, 3 * w);
  }
  uLongf n = compressBound(static_cast<uLong>(raw.size()));
  std::string z(n, '\0');
  if (compress2(reinterpret_cast<Bytef*>(z.data()), &n, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw std::runtime_error("zlib: compression failed");
  z.resize(n);
  std::ofstream f(path, std::ios::binary);
  if (!f) throw InputError(path, "cannot write");
  f.write("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<uint32_t>(w));
  put_u32(ihdr, static_cast<uint32_t>(h));
  ihdr += std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, no interlace
  chunk(f, "IHDR", ihdr);
  chunk(f, "IDAT", z);
  chunk(f, "IEND", "");
  if (!f) throw InputError(path, "write failed");
}

void write_terrain_png(const std::string& path, const Heightmap& h, const std::vector<Mission>& missions,
                       const Overlay& overlay, double mpp) {
  if (!(mpp > 0)) throw InputError("metres_per_pixel", "must be > 0");
  const int W = std::max(1, static_cast<int>(h.width() / mpp)), H = std::max(1, static_cast<int>(h.depth() / mpp));
  if (static_cast<double>(W) * H > 64e6) throw InputError("metres_per_pixel", "the picture would exceed 64 M pixels");
  float lo = *std::min_element(h.z.begin(), h.z.end()), hi = *std::max_element(h.z.begin(), h.z.end());
  std::vector<uint8_t> rgb(static_cast<std::size_t>(W) * H * 3);
  const auto px = [&](double x, double y, int& u, int& v) {
    u = static_cast<int>((x - h.x0) / mpp);
    v = H - 1 - static_cast<int>((y - h.y0) / mpp);  // north up
    return u >= 0 && v >= 0 && u < W && v < H;
  };
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const double x = h.x0 + (u + 0.5) * mpp, y = h.y0 + (H - 1 - v + 0.5) * mpp;
      const double z = h.height(x, y);
      const double gx = (h.height(x + mpp, y) - h.height(x - mpp, y)) / (2 * mpp);
      const double gy = (h.height(x, y + mpp) - h.height(x, y - mpp)) / (2 * mpp);
      const double shade = std::clamp(0.75 + 0.35 * (-gx - gy) / std::sqrt(1 + gx * gx + gy * gy), 0.0, 1.0);
      const double e = (hi > lo) ? (z - lo) / (hi - lo) : 0.5;  // darker low, brighter high, as the paper's DEMs
      const uint8_t g = static_cast<uint8_t>(std::clamp(255.0 * (0.15 + 0.7 * e) * shade, 0.0, 255.0));
      uint8_t* p = &rgb[(static_cast<std::size_t>(v) * W + u) * 3];
      p[0] = p[1] = p[2] = g;
    }
  const auto dot = [&](double x, double y, int r, uint8_t R, uint8_t G, uint8_t B) {
    int u, v;
    px(x, y, u, v);
    for (int dv = -r; dv <= r; ++dv)
      for (int du = -r; du <= r; ++du) {
        if (du * du + dv * dv > r * r || u + du < 0 || v + dv < 0 || u + du >= W || v + dv >= H) continue;
        uint8_t* p = &rgb[(static_cast<std::size_t>(v + dv) * W + u + du) * 3];
        p[0] = R, p[1] = G, p[2] = B;
      }
  };
  const auto line = [&](double x0, double y0, double x1, double y1, int r, uint8_t R, uint8_t G, uint8_t B) {
    const int n = std::max(1, static_cast<int>(std::hypot(x1 - x0, y1 - y0) / (mpp / 2)));
    for (int k = 0; k <= n; ++k) dot(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, r, R, G, B);
  };
  const int r = std::max(1, static_cast<int>(0.15 / mpp));
  for (const Mission& m : missions) line(m.sx, m.sy, m.gx, m.gy, std::max(0, r / 2), 255, 255, 255);
  for (std::size_t i = 1; i < overlay.planned.size(); ++i)
    line(overlay.planned[i - 1].x(), overlay.planned[i - 1].y(), overlay.planned[i].x(), overlay.planned[i].y(), r, 40, 110, 255);
  for (std::size_t i = 1; i < overlay.driven.size(); ++i)
    line(overlay.driven[i - 1].x(), overlay.driven[i - 1].y(), overlay.driven[i].x(), overlay.driven[i].y(), std::max(0, r / 2), 255, 220, 0);
  for (const Mission& m : missions) {
    dot(m.sx, m.sy, 3 * r, 0, 200, 0);
    dot(m.gx, m.gy, 3 * r, 230, 0, 0);
  }
  write_png(path, W, H, rgb);
}

}  // namespace muons::sim
