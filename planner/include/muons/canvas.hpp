#pragma once
// An RGB picture to draw maps on, written as PNG (zlib): pixels, lines, discs and text in a
// built-in 5 x 7 font (upper case, digits, common punctuation), and the furniture a map needs
// to be read by someone who did not make it: a legend, a scale bar, a north arrow.
#include <cstdint>
#include <string>
#include <vector>

namespace muons {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

class Canvas {
 public:
  Canvas(int width, int height, Rgb background = {255, 255, 255});
  int width() const { return width_; }
  int height() const { return height_; }
  const std::vector<uint8_t>& rgb() const { return rgb_; }

  // Everything is clipped to the picture.
  void set(int x, int y, Rgb c);
  Rgb get(int x, int y) const;
  void fill_rect(int x0, int y0, int x1, int y1, Rgb c);  // inclusive corners
  void frame_rect(int x0, int y0, int x1, int y1, Rgb c);
  void disc(double cx, double cy, double radius, Rgb c);
  void line(double x0, double y0, double x1, double y1, double width, Rgb c);
  // Text with its top-left corner at (x, y), each font pixel `scale` x `scale`; lower case
  // is drawn as upper case, characters outside the font as '?'.
  void text(int x, int y, const std::string& s, Rgb c, int scale = 1);
  static int text_width(const std::string& s, int scale = 1);
  static int text_height(int scale = 1) { return 7 * scale; }

  // Throws InputError(path, ...) when the file cannot be written.
  void write_png(const std::string& path) const;

 private:
  int width_, height_;
  std::vector<uint8_t> rgb_;
};

// 8-bit RGB rows, top first.
void write_png(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);

struct LegendEntry {
  Rgb colour;
  std::string label;
};
// Swatches and labels from (x, y) down; returns the y below the last.
int draw_legend(Canvas& c, int x, int y, const std::vector<LegendEntry>& entries, int scale = 2);
// A bar of a round length (1, 2 or 5 x 10^k m) close to `max_pixels` long, labelled, from
// (x, y) rightwards.
void draw_scale_bar(Canvas& c, int x, int y, double metres_per_pixel, int max_pixels, int scale = 2);
// An arrow pointing up (north, +y) with an "N", `size` pixels tall, centred on x from y down.
void draw_north_arrow(Canvas& c, int x, int y, int size, int scale = 2);

// A map picture's side panel from (x, y) down: the title's lines, the legend, a note under it,
// a scale bar (at most `width` - 40 pixels) and a north arrow.
void draw_map_panel(Canvas& c, int x, int y, int width, const std::vector<std::string>& title,
                    const std::vector<LegendEntry>& legend, const std::string& note, double metres_per_pixel,
                    int scale = 2);

}  // namespace muons
