#include "muons/canvas.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "muons/error.hpp"

namespace muons {
namespace {

struct Glyph {
  char c;
  std::array<uint8_t, 7> rows;  // 5 bits each, the most significant bit on the left
};

// A 5 x 7 font: enough for labels, numbers and units.
constexpr Glyph kFont[] = {
    {' ', {0, 0, 0, 0, 0, 0, 0}},
    {'0', {0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110}},
    {'1', {0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'2', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'3', {0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110}},
    {'4', {0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010}},
    {'5', {0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110}},
    {'6', {0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110}},
    {'7', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000}},
    {'8', {0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110}},
    {'9', {0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100}},
    {'A', {0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'B', {0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110}},
    {'C', {0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110}},
    {'D', {0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100}},
    {'E', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111}},
    {'F', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'G', {0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111}},
    {'H', {0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'I', {0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'J', {0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100}},
    {'K', {0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001}},
    {'L', {0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111}},
    {'M', {0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001}},
    {'N', {0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001}},
    {'O', {0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'P', {0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'Q', {0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101}},
    {'R', {0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001}},
    {'S', {0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110}},
    {'T', {0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100}},
    {'U', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'V', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100}},
    {'W', {0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010}},
    {'X', {0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001}},
    {'Y', {0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100, 0b00100}},
    {'Z', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111}},
    {'.', {0, 0, 0, 0, 0, 0b01100, 0b01100}},
    {',', {0, 0, 0, 0, 0b01100, 0b00100, 0b01000}},
    {'-', {0, 0, 0, 0b11111, 0, 0, 0}},
    {'_', {0, 0, 0, 0, 0, 0, 0b11111}},
    {':', {0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0}},
    {'/', {0, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0}},
    {'(', {0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010}},
    {')', {0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000}},
    {'%', {0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011}},
    {'+', {0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0}},
    {'=', {0, 0, 0b11111, 0, 0b11111, 0, 0}},
    {'\'', {0b01100, 0b00100, 0b01000, 0, 0, 0, 0}},
    {'<', {0b00010, 0b00100, 0b01000, 0b10000, 0b01000, 0b00100, 0b00010}},
    {'>', {0b01000, 0b00100, 0b00010, 0b00001, 0b00010, 0b00100, 0b01000}},
    {'#', {0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010}},
    {'@', {0b01110, 0b10001, 0b10111, 0b10101, 0b10111, 0b10000, 0b01110}},
    {'?', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100}},
};

const Glyph& glyph(char ch) {
  const char up = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  for (const Glyph& g : kFont)
    if (g.c == up) return g;
  return kFont[sizeof kFont / sizeof kFont[0] - 1];  // '?'
}

void put_u32(std::string& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out += static_cast<char>((v >> s) & 0xff);
}

void png_chunk(std::ofstream& f, const char* type, const std::string& data) {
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
  png_chunk(f, "IHDR", ihdr);
  png_chunk(f, "IDAT", z);
  png_chunk(f, "IEND", "");
  if (!f) throw InputError(path, "write failed");
}

Canvas::Canvas(int width, int height, Rgb bg) : width_(width), height_(height) {
  if (width < 1 || height < 1 || static_cast<double>(width) * height > 64e6)
    throw InputError("picture", std::to_string(width) + " x " + std::to_string(height) + " pixels: give 1 to 64 M");
  rgb_.resize(static_cast<std::size_t>(width) * height * 3);
  for (std::size_t i = 0; i < rgb_.size(); i += 3) rgb_[i] = bg.r, rgb_[i + 1] = bg.g, rgb_[i + 2] = bg.b;
}

void Canvas::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return;
  uint8_t* p = &rgb_[(static_cast<std::size_t>(y) * width_ + x) * 3];
  p[0] = c.r, p[1] = c.g, p[2] = c.b;
}

Rgb Canvas::get(int x, int y) const {
  if (x < 0 || y < 0 || x >= width_ || y >= height_) return {};
  const uint8_t* p = &rgb_[(static_cast<std::size_t>(y) * width_ + x) * 3];
  return {p[0], p[1], p[2]};
}

void Canvas::fill_rect(int x0, int y0, int x1, int y1, Rgb c) {
  for (int y = std::max(0, std::min(y0, y1)); y <= std::min(height_ - 1, std::max(y0, y1)); ++y)
    for (int x = std::max(0, std::min(x0, x1)); x <= std::min(width_ - 1, std::max(x0, x1)); ++x) set(x, y, c);
}

void Canvas::frame_rect(int x0, int y0, int x1, int y1, Rgb c) {
  fill_rect(x0, y0, x1, y0, c);
  fill_rect(x0, y1, x1, y1, c);
  fill_rect(x0, y0, x0, y1, c);
  fill_rect(x1, y0, x1, y1, c);
}

void Canvas::disc(double cx, double cy, double r, Rgb c) {
  for (int y = static_cast<int>(std::floor(cy - r)); y <= static_cast<int>(std::ceil(cy + r)); ++y)
    for (int x = static_cast<int>(std::floor(cx - r)); x <= static_cast<int>(std::ceil(cx + r)); ++x)
      if ((x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - cy) * (y + 0.5 - cy) <= r * r) set(x, y, c);
}

void Canvas::line(double x0, double y0, double x1, double y1, double width, Rgb c) {
  const int n = std::max(1, static_cast<int>(std::ceil(2 * std::hypot(x1 - x0, y1 - y0))));
  for (int k = 0; k <= n; ++k) disc(x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, std::max(0.5, width / 2), c);
}

void Canvas::text(int x, int y, const std::string& s, Rgb c, int scale) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Glyph& g = glyph(s[i]);
    const int gx = x + static_cast<int>(i) * 6 * scale;
    for (int row = 0; row < 7; ++row)
      for (int col = 0; col < 5; ++col)
        if (g.rows[row] & (0b10000 >> col))
          fill_rect(gx + col * scale, y + row * scale, gx + (col + 1) * scale - 1, y + (row + 1) * scale - 1, c);
  }
}

int Canvas::text_width(const std::string& s, int scale) {
  return s.empty() ? 0 : static_cast<int>(s.size()) * 6 * scale - scale;
}

void Canvas::write_png(const std::string& path) const { muons::write_png(path, width_, height_, rgb_); }

int draw_legend(Canvas& c, int x, int y, const std::vector<LegendEntry>& entries, int scale) {
  const int h = Canvas::text_height(scale), step = h + 4 * scale;
  for (const LegendEntry& e : entries) {
    c.fill_rect(x, y, x + 2 * h, y + h - 1, e.colour);
    c.frame_rect(x, y, x + 2 * h, y + h - 1, {0, 0, 0});
    c.text(x + 2 * h + 3 * scale, y, e.label, {0, 0, 0}, scale);
    y += step;
  }
  return y;
}

void draw_scale_bar(Canvas& c, int x, int y, double mpp, int max_pixels, int scale) {
  if (!(mpp > 0) || max_pixels < 1) return;
  const double most = mpp * max_pixels;
  double len = std::pow(10.0, std::floor(std::log10(most)));
  for (const double m : {5.0, 2.0})
    if (len * m <= most) {
      len *= m;
      break;
    }
  const int px = std::max(1, static_cast<int>(std::lround(len / mpp)));
  const int h = 2 * scale;
  // Two halves, black and white, as on printed maps.
  c.fill_rect(x, y, x + px / 2, y + h, {0, 0, 0});
  c.fill_rect(x + px / 2, y, x + px, y + h, {255, 255, 255});
  c.frame_rect(x, y, x + px, y + h, {0, 0, 0});
  char label[32];
  if (len >= 1000) std::snprintf(label, sizeof label, "%g KM", len / 1000);
  else std::snprintf(label, sizeof label, "%g M", len);
  c.text(x, y + h + 3 * scale, "0", {0, 0, 0}, scale);
  c.text(x + px - Canvas::text_width(label, scale), y + h + 3 * scale, label, {0, 0, 0}, scale);
}

void draw_north_arrow(Canvas& c, int x, int y, int size, int scale) {
  const int letter = Canvas::text_height(scale) + 2 * scale;
  c.text(x - Canvas::text_width("N", scale) / 2, y, "N", {0, 0, 0}, scale);
  const int top = y + letter, bottom = y + size;
  const double half = std::max(3.0, size / 5.0);
  // A filled triangle head over a shaft.
  for (int row = top; row <= top + static_cast<int>(2 * half); ++row) {
    const double w = half * (row - top) / (2 * half);
    c.fill_rect(static_cast<int>(x - w), row, static_cast<int>(x + w), row, {0, 0, 0});
  }
  c.line(x, top + 2 * half, x, bottom, std::max(2, scale), {0, 0, 0});
}

void draw_map_panel(Canvas& c, int x, int y, int width, const std::vector<std::string>& title,
                    const std::vector<LegendEntry>& legend, const std::string& note, double mpp, int scale) {
  for (const std::string& line : title) {
    c.text(x, y, line, {0, 0, 0}, scale);
    y += Canvas::text_height(scale) + 3 * scale;
  }
  y = draw_legend(c, x, y + 4 * scale, legend, scale) + 2 * scale;
  c.text(x, y, note, {0, 0, 0}, scale);
  y += Canvas::text_height(scale) + 10 * scale;
  draw_scale_bar(c, x, y, mpp, width - 40, scale);
  draw_north_arrow(c, x + 20, y + 40, 70, scale);
}

}  // namespace muons
