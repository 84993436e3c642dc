#include "muons/region_assessment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "muons/error.hpp"

namespace muons {

std::vector<double> evenly_spaced_headings(int n, const std::string& field) {
  if (n < 1 || n > kMaxRegionHeadings)
    throw InputError(field, std::to_string(n) + " headings: give 1 to " + std::to_string(kMaxRegionHeadings));
  std::vector<double> h(n);
  for (int i = 0; i < n; ++i) h[i] = 2.0 * M_PI * i / n;
  return h;
}

namespace {
// Columns and rows of the box at its resolution (as doubles: validation compares them to the
// limits before any is made an int).
std::pair<double, double> grid_size(const RegionSpec& s) {
  return {std::ceil((s.max_x - s.min_x) / s.resolution), std::ceil((s.max_y - s.min_y) / s.resolution)};
}
}  // namespace

void validate_region(const RegionSpec& s) {
  for (const auto& [v, name] : {std::pair{s.min_x, "min_x"}, {s.min_y, "min_y"}, {s.max_x, "max_x"}, {s.max_y, "max_y"}})
    if (!std::isfinite(v)) throw InputError(name, "must be a finite number (m)");
  if (s.max_x <= s.min_x) throw InputError("max_x", "must be larger than min_x (the box is empty)");
  if (s.max_y <= s.min_y) throw InputError("max_y", "must be larger than min_y (the box is empty)");
  if (!std::isfinite(s.resolution) || s.resolution <= 0)
    throw InputError("resolution", "must be a positive number of metres per cell");
  if (s.z_from && !std::isfinite(*s.z_from)) throw InputError("z_from", "must be a finite number (m)");
  if (s.headings.empty()) throw InputError("headings", "give at least one heading (rad), or worst over N");
  if (static_cast<int>(s.headings.size()) > kMaxRegionHeadings)
    throw InputError("headings", std::to_string(s.headings.size()) + " headings, more than " +
                                     std::to_string(kMaxRegionHeadings));
  for (double h : s.headings)
    if (!std::isfinite(h)) throw InputError("headings", "every heading must be a finite number (rad)");
  const auto [cols, rows] = grid_size(s);
  if (cols * rows > static_cast<double>(kMaxRegionCells)) {
    // Counts beyond any integer type (a 1e60 m box at 1 m cells) are written as such.
    const auto count = [](double v) {
      char b[40];
      std::snprintf(b, sizeof b, v < 1e15 ? "%.0f" : "%.3g", v);
      return std::string(b);
    };
    throw InputError("resolution", "the box at " + std::to_string(s.resolution) + " m is " + count(cols) + " x " +
                                       count(rows) + " cells, more than " + std::to_string(kMaxRegionCells) +
                                       ": coarsen it or split the box");
  }
  if (cols * rows * static_cast<double>(s.headings.size()) > static_cast<double>(kMaxRegionEvaluations))
    throw InputError("headings", std::to_string(static_cast<int64_t>(cols * rows)) + " cells x " +
                                     std::to_string(s.headings.size()) + " headings is more than " +
                                     std::to_string(kMaxRegionEvaluations) + " assessments: fewer headings or a coarser grid");
}

RegionGrid region_grid(const RegionSpec& s) {
  RegionGrid g;
  g.min_x = s.min_x;
  g.max_y = s.max_y;
  g.resolution = s.resolution;
  const auto [cols, rows] = grid_size(s);
  g.columns = static_cast<int>(cols);
  g.rows = static_cast<int>(rows);
  return g;
}

uint8_t VerdictTable::index(TaReason reason) {
  const auto it = std::find(names_.begin(), names_.end(), reason.name());
  if (it != names_.end()) return static_cast<uint8_t>(it - names_.begin());
  if (names_.size() > std::numeric_limits<uint8_t>::max()) throw std::length_error("more than 256 TA reasons");
  names_.emplace_back(reason.name());
  return static_cast<uint8_t>(names_.size() - 1);
}

namespace {

RegionCell to_cell(const Assessment& a, bool surface, VerdictTable& verdicts) {
  RegionCell c;
  c.verdict = verdicts.index(a.traversable ? TaReason::Traversable : a.reason);
  c.roll = static_cast<float>(a.pose.roll);
  c.pitch = static_cast<float>(a.pose.pitch);
  c.roughness = static_cast<float>(a.roughness);
  c.points = a.points;
  c.level = surface ? static_cast<float>(a.pose.z) : std::numeric_limits<float>::quiet_NaN();
  return c;
}

// Folds another heading's cell into the worst so far: the first failing heading names the
// verdict; roll, pitch and roughness keep their largest magnitude, points the fewest.
void fold_worst(RegionCell& worst, const RegionCell& c) {
  if (worst.verdict == 0 && c.verdict != 0) worst.verdict = c.verdict;
  if (std::abs(c.roll) > std::abs(worst.roll)) worst.roll = c.roll;
  if (std::abs(c.pitch) > std::abs(worst.pitch)) worst.pitch = c.pitch;
  worst.roughness = std::max(worst.roughness, c.roughness);
  worst.points = std::min(worst.points, c.points);
}

}  // namespace

bool assess_region(const TerrainAssessor& ta, const RegionSpec& spec, VerdictTable& verdicts,
                   const RegionRowSink& sink) {
  validate_region(spec);
  const RegionGrid g = region_grid(spec);
  const std::size_t nlayers = spec.worst ? 1 : spec.headings.size();
  std::vector<std::vector<RegionCell>> row(nlayers, std::vector<RegionCell>(g.columns));
  for (int r = 0; r < g.rows; ++r) {
    const double y = g.centre_y(r);
    for (int col = 0; col < g.columns; ++col) {
      const double x = g.centre_x(col);
      const std::optional<double> z = ta.surface_under(x, y, spec.z_from);
      for (std::size_t h = 0; h < spec.headings.size(); ++h) {
        // With no surface, assess() gives the verdict (hole or off_map) without a cast of its own.
        const Assessment a = z ? ta.assess_at(x, y, *z, spec.headings[h]) : ta.assess(x, y, spec.headings[h], spec.z_from);
        const RegionCell c = to_cell(a, z.has_value(), verdicts);
        if (!spec.worst) row[h][col] = c;
        else if (h == 0) row[0][col] = c;
        else fold_worst(row[0][col], c);
      }
    }
    if (!sink(r, row)) return false;
  }
  return true;
}

RegionAssessment assess_region(const TerrainAssessor& ta, const RegionSpec& spec) {
  validate_region(spec);
  RegionAssessment out;
  out.grid = region_grid(spec);
  out.headings = spec.headings;
  out.worst = spec.worst;
  VerdictTable verdicts;
  const uint64_t before = ta.evaluations();
  assess_region(ta, spec, verdicts, [&](int, const std::vector<std::vector<RegionCell>>& row) {
    out.layers.resize(row.size());
    for (std::size_t l = 0; l < row.size(); ++l) out.layers[l].insert(out.layers[l].end(), row[l].begin(), row[l].end());
    return true;
  });
  out.verdicts = verdicts.names();
  out.evaluations = ta.evaluations() - before;
  return out;
}

}  // namespace muons
