#include "picture.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "muons/canvas.hpp"
#include "muons/error.hpp"
#include "muons/region_picture.hpp"

namespace muons::sim {

void write_terrain_png(const std::string& path, const Heightmap& h, const std::vector<Mission>& missions,
                       const Overlay& overlay, double mpp) {
  if (!(mpp > 0)) throw InputError("metres_per_pixel", "must be > 0");
  const int W = std::max(1, static_cast<int>(h.width() / mpp)), H = std::max(1, static_cast<int>(h.depth() / mpp));
  if (static_cast<double>(W) * H > 64e6) throw InputError("metres_per_pixel", "the picture would exceed 64 M pixels");
  const int scale = 2, margin = 12, panel = 300;
  Canvas c(margin + W + margin + panel, std::max(margin + H + margin, 560));
  float lo = *std::min_element(h.z.begin(), h.z.end()), hi = *std::max_element(h.z.begin(), h.z.end());
  const auto px = [&](double x, double y) {
    return Eigen::Vector2d(margin + (x - h.x0) / mpp, margin + H - (y - h.y0) / mpp);  // north up
  };
  const RegionAssessment* ta = overlay.ta ? &*overlay.ta : nullptr;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const double x = h.x0 + (u + 0.5) * mpp, y = h.y0 + (H - 1 - v + 0.5) * mpp;
      const double z = h.height(x, y);
      const double gx = (h.height(x + mpp, y) - h.height(x - mpp, y)) / (2 * mpp);
      const double gy = (h.height(x, y + mpp) - h.height(x, y - mpp)) / (2 * mpp);
      const double shade = std::clamp(0.75 + 0.35 * (-gx - gy) / std::sqrt(1 + gx * gx + gy * gy), 0.0, 1.0);
      const double e = (hi > lo) ? (z - lo) / (hi - lo) : 0.5;  // darker low, brighter high, as the paper's DEMs
      const double g = std::clamp(255.0 * (0.15 + 0.7 * e) * shade, 0.0, 255.0);
      Rgb colour{static_cast<uint8_t>(g), static_cast<uint8_t>(g), static_cast<uint8_t>(g)};
      if (ta) {  // failing cells: half their verdict's colour over the relief
        const RegionGrid& rg = ta->grid;
        const int col = static_cast<int>(std::floor((x - rg.min_x) / rg.resolution));
        const int row = static_cast<int>(std::floor((rg.max_y - y) / rg.resolution));
        if (col >= 0 && row >= 0 && col < rg.columns && row < rg.rows) {
          const RegionCell& cell = ta->layers[0][static_cast<std::size_t>(row) * rg.columns + col];
          if (cell.verdict != 0) {
            const Rgb t = verdict_colour(ta->verdicts[cell.verdict]);
            colour = {static_cast<uint8_t>((colour.r + t.r) / 2), static_cast<uint8_t>((colour.g + t.g) / 2),
                      static_cast<uint8_t>((colour.b + t.b) / 2)};
          }
        }
      }
      c.set(margin + u, margin + v, colour);
    }
  c.frame_rect(margin - 1, margin - 1, margin + W, margin + H, {0, 0, 0});
  const double r = std::max(1.0, 0.15 / mpp);
  const auto polyline = [&](const std::vector<Eigen::Vector3d>& pts, double width, Rgb colour) {
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const Eigen::Vector2d a = px(pts[i - 1].x(), pts[i - 1].y()), b = px(pts[i].x(), pts[i].y());
      c.line(a.x(), a.y(), b.x(), b.y(), width, colour);
    }
  };
  for (const Mission& m : missions) {
    const Eigen::Vector2d a = px(m.sx, m.sy), b = px(m.gx, m.gy);
    c.line(a.x(), a.y(), b.x(), b.y(), std::max(1.0, r), {255, 255, 255});
  }
  polyline(overlay.planned, 2 * r, {40, 110, 255});
  polyline(overlay.driven, std::max(1.0, r), {255, 220, 0});
  for (const Mission& m : missions) {
    const std::string n = std::to_string(m.index);
    for (const auto& [x, y, colour] : {std::tuple{m.sx, m.sy, Rgb{0, 200, 0}}, {m.gx, m.gy, Rgb{230, 0, 0}}}) {
      const Eigen::Vector2d p = px(x, y);
      c.disc(p.x(), p.y(), 3 * r + 1, {0, 0, 0});
      c.disc(p.x(), p.y(), 3 * r, colour);
      // The mission's number beside its start and its goal, white on a dark box.
      const int tx = static_cast<int>(p.x() + 3 * r + 3), ty = static_cast<int>(p.y()) - Canvas::text_height(scale) / 2;
      c.fill_rect(tx - 1, ty - 1, tx + Canvas::text_width(n, scale), ty + Canvas::text_height(scale), {0, 0, 0});
      c.text(tx, ty, n, {255, 255, 255}, scale);
    }
  }
  // The panel.
  std::vector<LegendEntry> legend = {{{0, 200, 0}, "start (mission #)"}, {{230, 0, 0}, "goal"},
                                     {{255, 255, 255}, "straight line"}};
  if (!overlay.planned.empty()) legend.push_back({{40, 110, 255}, "planned path"});
  if (!overlay.driven.empty()) legend.push_back({{255, 220, 0}, "driven"});
  if (ta)
    for (std::size_t v = 1; v < ta->verdicts.size(); ++v) legend.push_back({verdict_colour(ta->verdicts[v]), "TA: " + ta->verdicts[v]});
  const std::vector<std::string> title = overlay.title.empty() ? std::vector<std::string>{} : std::vector<std::string>{overlay.title};
  draw_map_panel(c, margin + W + margin + 8, margin, panel, title, legend, "bright: high", mpp, scale);
  c.write_png(path);
}

}  // namespace muons::sim
