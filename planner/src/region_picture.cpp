#include "muons/region_picture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "muons/error.hpp"

namespace muons {

Rgb verdict_colour(const std::string& v) {
  static const std::map<std::string, Rgb> colours = {
      {"traversable", {60, 180, 75}}, {"roll", {245, 130, 48}},   {"pitch", {255, 215, 0}},
      {"rough", {145, 30, 180}},      {"obstacle", {220, 20, 60}}, {"hole", {50, 50, 50}},
      {"off_map", {255, 255, 255}},   {"sparse", {120, 200, 240}}, {"keep_out", {90, 90, 90}}, {"clearance", {170, 110, 40}},
      {"rough_climb", {240, 50, 230}}, {"level_change", {250, 190, 212}}, {"ta_cost", {128, 128, 0}}};
  const auto it = colours.find(v);
  return it == colours.end() ? Rgb{0, 90, 200} : it->second;
}

namespace {

// Darker the steeper the fitted plane: full colour on the flat, 65 % at 0.8 rad and beyond.
Rgb shaded(Rgb c, const RegionCell& cell) {
  if (!std::isfinite(cell.level)) return c;
  const double slope = std::atan(std::hypot(std::tan(cell.roll), std::tan(cell.pitch)));
  const double k = 1.0 - 0.35 * std::clamp(slope / 0.8, 0.0, 1.0);
  return {static_cast<uint8_t>(c.r * k), static_cast<uint8_t>(c.g * k), static_cast<uint8_t>(c.b * k)};
}

}  // namespace

Canvas region_picture(const RegionAssessment& region, const RegionPictureOptions& o) {
  const RegionGrid& g = region.grid;
  if (o.layer < 0 || o.layer >= static_cast<int>(region.layers.size()))
    throw InputError("layer", std::to_string(o.layer) + ": the region has " + std::to_string(region.layers.size()) + " layers");
  const auto& cells = region.layers[o.layer];
  if (cells.size() != static_cast<std::size_t>(g.columns) * g.rows)
    throw InputError("region", std::to_string(cells.size()) + " cells for a " + std::to_string(g.columns) + " x " +
                                   std::to_string(g.rows) + " grid");
  const int px = std::max(1, o.map_pixels / std::max(g.columns, g.rows));  // pixels per cell
  const int scale = 2, margin = 12, panel = 300;
  const int map_w = g.columns * px, map_h = g.rows * px;
  Canvas c(margin + map_w + margin + panel, std::max(margin + map_h + margin, 520), {255, 255, 255});
  const double mpp = g.resolution / px;
  const auto to_px = [&](const Eigen::Vector2d& p) {
    return Eigen::Vector2d(margin + (p.x() - g.min_x) / mpp, margin + (g.max_y - p.y()) / mpp);
  };
  std::map<uint8_t, bool> used;
  for (int r = 0; r < g.rows; ++r)
    for (int col = 0; col < g.columns; ++col) {
      const RegionCell& cell = cells[static_cast<std::size_t>(r) * g.columns + col];
      used[cell.verdict] = true;
      const std::string& name = region.verdicts.at(cell.verdict);
      const Rgb colour = shaded(verdict_colour(name), cell);
      c.fill_rect(margin + col * px, margin + r * px, margin + (col + 1) * px - 1, margin + (r + 1) * px - 1, colour);
    }
  c.frame_rect(margin - 1, margin - 1, margin + map_w, margin + map_h, {0, 0, 0});
  // The path: black over a white halo, so that it reads on every colour.
  const double width = std::max(2.0, 0.006 * std::max(map_w, map_h));
  for (const auto& [w, colour] : {std::pair{width + 3, Rgb{255, 255, 255}}, {width, Rgb{0, 0, 0}}})
    for (std::size_t i = 1; i < o.path.size(); ++i) {
      const Eigen::Vector2d a = to_px(o.path[i - 1]), b = to_px(o.path[i]);
      c.line(a.x(), a.y(), b.x(), b.y(), w, colour);
    }
  const auto endpoint = [&](const std::optional<Eigen::Vector2d>& p, const char* letter, Rgb fill) {
    if (!p) return;
    const Eigen::Vector2d q = to_px(*p);
    const double rad = Canvas::text_height(scale) * 0.9;
    c.disc(q.x(), q.y(), rad + 2, {0, 0, 0});
    c.disc(q.x(), q.y(), rad, fill);
    c.text(static_cast<int>(q.x()) - Canvas::text_width(letter, scale) / 2 + 1, static_cast<int>(q.y()) - Canvas::text_height(scale) / 2,
           letter, {255, 255, 255}, scale);
  };
  endpoint(o.start ? o.start : (o.path.empty() ? std::nullopt : std::optional(o.path.front())), "S", {0, 90, 200});
  endpoint(o.goal ? o.goal : (o.path.empty() ? std::nullopt : std::optional(o.path.back())), "G", {200, 0, 0});

  // The panel: title, legend (the verdicts in the picture), scale bar, north arrow.
  std::vector<LegendEntry> legend;
  for (const auto& [v, _] : used) legend.push_back({verdict_colour(region.verdicts[v]), region.verdicts[v]});
  if (!o.path.empty()) legend.push_back({{0, 0, 0}, "path"});
  draw_map_panel(c, margin + map_w + margin + 8, margin, panel, o.title, legend, "darker: steeper", mpp, scale);
  return c;
}

void write_region_png(const std::string& path, const RegionAssessment& region, const RegionPictureOptions& options) {
  region_picture(region, options).write_png(path);
}

}  // namespace muons
