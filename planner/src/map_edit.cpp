#include "muons/map_edit.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>

#include "map_ingest.hpp"
#include "muons/error.hpp"

namespace muons {
namespace {

double polygon_area(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d& u = p[i];
    const Eigen::Vector2d& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return 0.5 * std::abs(a);
}

// The new scan's beams binned by direction from the sensor: rows of elevation `step` rad,
// each cut into azimuth bins about `step` wide on the sphere, so a bin holds the beams within
// about `step` of each other however high it looks.
class BeamBins {
 public:
  BeamBins(const PointList& hits, const Eigen::Vector3d& origin, double step) : origin_(origin), step_(step) {
    rows_ = static_cast<int>(std::ceil(M_PI / step_));
    for (uint32_t k = 0; k < hits.size(); ++k) {
      const Eigen::Vector3d d = hits[k].cast<double>() - origin_;
      const double range = d.norm();
      if (range < 1e-6) continue;
      max_range_ = std::max(max_range_, range);
      const auto [row, col] = cell(d);
      bins_[key(row, col)].push_back(k);
    }
  }

  double max_range() const { return max_range_; }

  // Calls f(k) for every beam whose direction may lie within `angle` rad of direction d.
  template <class F>
  void for_each_near(const Eigen::Vector3d& d, double angle, F&& f) const {
    const auto [row, col] = cell(d);
    const int k = std::min(kMaxReach, static_cast<int>(std::ceil(angle / step_)));
    for (int r = std::max(0, row - k); r <= std::min(rows_ - 1, row + k); ++r) {
      const int n = columns(r);
      const double el = elevation_of(r), width = 2 * M_PI / n;
      // Azimuth reach at this row: the angle seen on a circle of latitude cos(el) wide.
      const double reach_az = (angle + step_) / std::max(1e-3, std::cos(std::min(std::abs(el) + step_, M_PI / 2)));
      const int ka = std::min(n / 2, static_cast<int>(std::ceil(reach_az / width)));
      const double az = std::atan2(d.y(), d.x());
      const int c0 = column_of(az, n);
      const bool whole_row = 2 * ka + 1 >= n;  // each bin once, not twice round the circle
      for (int c = whole_row ? 0 : c0 - ka; c <= (whole_row ? n - 1 : c0 + ka); ++c) {
        auto it = bins_.find(key(r, ((c % n) + n) % n));
        if (it == bins_.end()) continue;
        for (uint32_t b : it->second) f(b);
      }
    }
  }

 private:
  // Beyond this many bins either way the search stops: points nearer the sensor than
  // clear_radius / sin(kMaxReach * step) are kept (a lidar sees nothing that close).
  static constexpr int kMaxReach = 8;

  int columns(int row) const {
    const double el = elevation_of(row);
    return std::max(1, static_cast<int>(std::floor(2 * M_PI * std::cos(el) / step_)));
  }
  double elevation_of(int row) const { return -M_PI / 2 + (row + 0.5) * step_; }
  int column_of(double az, int n) const {
    return std::clamp(static_cast<int>(std::floor((az + M_PI) / (2 * M_PI) * n)), 0, n - 1);
  }
  std::pair<int, int> cell(const Eigen::Vector3d& d) const {
    const double el = std::atan2(d.z(), std::hypot(d.x(), d.y()));
    const int row = std::clamp(static_cast<int>(std::floor((el + M_PI / 2) / step_)), 0, rows_ - 1);
    return {row, column_of(std::atan2(d.y(), d.x()), columns(row))};
  }
  static int64_t key(int row, int col) { return (static_cast<int64_t>(row) << 32) | static_cast<uint32_t>(col); }

  Eigen::Vector3d origin_;
  double step_;
  int rows_ = 0;
  double max_range_ = 0;
  std::unordered_map<int64_t, std::vector<uint32_t>> bins_;
};

}  // namespace

void validate_edit(const MapEdit& edit) {
  for (std::size_t i = 0; i < edit.remove.size(); ++i) {
    const EditRegion& r = edit.remove[i];
    const std::string field = "remove[" + std::to_string(i) + "]";
    if (r.polygon.size() < 3)
      throw InputError(field + ".polygon", "has " + std::to_string(r.polygon.size()) + " corners; a region needs 3 or more");
    for (const Eigen::Vector2d& v : r.polygon)
      if (!v.allFinite()) throw InputError(field + ".polygon", "has a corner that is not a finite number");
    if (!(polygon_area(r.polygon) > 1e-6)) throw InputError(field + ".polygon", "has no area");
    if ((r.z_min && !std::isfinite(*r.z_min)) || (r.z_max && !std::isfinite(*r.z_max)))
      throw InputError(field + ".z", "z_min and z_max must be finite numbers");
    if (r.z_min && r.z_max && !(*r.z_min < *r.z_max))
      throw InputError(field + ".z", "z_min must be below z_max");
  }
  for (std::size_t k = 0; k < edit.add.size(); ++k)
    if (!edit.add[k].allFinite()) throw InputError("add", "point " + std::to_string(k) + " is not finite");
  if (edit.sensor_origin && !edit.sensor_origin->allFinite())
    throw InputError("sensor_origin", "must be finite numbers");
  if (edit.sensor_origin && edit.add.empty())
    throw InputError("sensor_origin", "given without a scan to add: there are no beams to clear along");
  if (!(edit.clear_radius > 0) || !(edit.clear_margin >= 0))
    throw InputError("clear_radius", "must be > 0, and clear_margin >= 0");
  if (edit.remove.empty() && edit.add.empty())
    throw InputError("update", "adds no points and removes no region: it would change nothing");
}

bool region_contains(const EditRegion& region, double x, double y, double z) {
  if ((region.z_min && z < *region.z_min) || (region.z_max && z > *region.z_max)) return false;
  // Crossings of a ray towards +x; points on an edge count as inside.
  bool inside = false;
  const auto& p = region.polygon;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    const Eigen::Vector2d &a = p[i], &b = p[j];
    const double cross = (b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x());
    if (std::abs(cross) <= 1e-12 && std::min(a.x(), b.x()) <= x && x <= std::max(a.x(), b.x()) &&
        std::min(a.y(), b.y()) <= y && y <= std::max(a.y(), b.y()))
      return true;
    if ((a.y() > y) != (b.y() > y) && x < (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()) + a.x()) inside = !inside;
  }
  return inside;
}

namespace {

// What an edit does to the points a map already holds: 0 kept, 1 in a removal region, 2 on
// the way of a new beam.
class EditFate {
 public:
  explicit EditFate(const MapEdit& edit) : edit_(edit), r2_(edit.clear_radius * edit.clear_radius) {
    // Bins as wide as the clearing angle at 10 m: a beam or two each, a few searched per point.
    if (edit.sensor_origin) {
      beams_.emplace(edit.add, *edit.sensor_origin, std::clamp(edit.clear_radius / 10.0, 1e-3, 0.05));
      // A cleared point lies within clear_radius of a beam: inside the box of the beams' ends.
      const Eigen::Vector3d& o = *edit.sensor_origin;
      beam_box_ = Eigen::Vector4d(o.x(), o.y(), o.x(), o.y());
      for (const Point& p : edit.add) grow(beam_box_, p.x(), p.y());
      beam_box_ += Eigen::Vector4d(-edit.clear_radius, -edit.clear_radius, edit.clear_radius, edit.clear_radius);
    }
    // Each region's xy box: almost every point of a large map lies outside all of them.
    for (const EditRegion& r : edit.remove) {
      Eigen::Vector4d b(r.polygon[0].x(), r.polygon[0].y(), r.polygon[0].x(), r.polygon[0].y());
      for (const Eigen::Vector2d& v : r.polygon) grow(b, v.x(), v.y());
      boxes_.push_back(b);
    }
  }

  // Whether a point inside `b` may go (false: every point there is kept).
  bool may_touch(const Bounds& b) const {
    return (beams_ && b.overlaps_xy(beam_box_)) ||
           std::any_of(boxes_.begin(), boxes_.end(), [&](const Eigen::Vector4d& box) { return b.overlaps_xy(box); });
  }

  uint8_t operator()(const Point& p) const {
    for (std::size_t i = 0; i < edit_.remove.size(); ++i) {
      const Eigen::Vector4d& b = boxes_[i];
      if (p.x() < b[0] || p.y() < b[1] || p.x() > b[2] || p.y() > b[3]) continue;
      if (region_contains(edit_.remove[i], p.x(), p.y(), p.z())) return 1;
    }
    if (!beams_) return 0;
    const Eigen::Vector3d d = p.cast<double>() - *edit_.sensor_origin;
    const double range_to = d.norm();
    if (!(range_to > 1e-6 && range_to < beams_->max_range() + edit_.clear_radius)) return 0;
    const double angle = std::asin(std::min(1.0, edit_.clear_radius / range_to));
    bool drop = false;
    beams_->for_each_near(d, angle, [&](uint32_t b) {
      if (drop) return;
      const Eigen::Vector3d beam = edit_.add[b].cast<double>() - *edit_.sensor_origin;
      const double len = beam.norm();
      const double t = d.dot(beam) / len;  // how far along the beam p lies
      if (t <= 0 || t >= len - edit_.clear_margin) return;
      // A beam passing over a point does not clear it: a low sensor's beams graze the ground
      // a few cm above its points for metres; the space at the point's height was seen free
      // only by a beam that passed at or below it.
      if (beam.z() * t / len > d.z()) return;
      if (range_to * range_to - t * t <= r2_) drop = true;
    });
    return drop ? 2 : 0;
  }

  // The fates of `points`, decided in parallel.
  std::vector<uint8_t> of(const PointList& points) const {
    std::vector<uint8_t> fate(points.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t k = r.begin(); k != r.end(); ++k) fate[k] = (*this)(points[k]);
    });
    return fate;
  }

 private:
  static void grow(Eigen::Vector4d& b, double x, double y) {
    b << std::min(b[0], x), std::min(b[1], y), std::max(b[2], x), std::max(b[3], y);
  }
  const MapEdit& edit_;
  double r2_;
  std::optional<BeamBins> beams_;
  Eigen::Vector4d beam_box_ = Eigen::Vector4d::Zero();
  std::vector<Eigen::Vector4d> boxes_;
};

// The points of `points` whose fate is 0 (appended to `kept`); the others to `removed`.
void sort_out(const PointList& points, const std::vector<uint8_t>& fate, PointList& kept, PointList* removed, EditReport& rep) {
  for (std::size_t k = 0; k < points.size(); ++k) {
    rep.removed_in_regions += fate[k] == 1;
    rep.cleared_by_beams += fate[k] == 2;
    if (!fate[k]) kept.push_back(points[k]);
    else if (removed) removed->push_back(points[k]);
  }
}

}  // namespace

PointList apply_edit(const PointList& points, const MapEdit& edit, EditReport* report, PointList* removed) {
  validate_edit(edit);
  const std::vector<uint8_t> fate = EditFate(edit).of(points);
  const std::size_t kept = static_cast<std::size_t>(std::count(fate.begin(), fate.end(), uint8_t{0}));
  EditReport rep;
  PointList out;
  ingest::allocate(out, kept + edit.add.size());
  out.clear();
  sort_out(points, fate, out, removed, rep);
  out.insert(out.end(), edit.add.begin(), edit.add.end());
  rep.added = edit.add.size();
  if (report) *report = rep;
  return out;
}

PointTiles apply_edit(const PointTiles& points, const MapEdit& edit, EditReport* report, PointList* removed) {
  validate_edit(edit);
  const EditFate fate(edit);
  EditReport rep;
  // The scan's points square by square, in their order.
  std::map<std::pair<int, int>, PointList> added;  // by (j, i)
  for (const Point& p : edit.add) {
    const auto [i, j] = PointTiles::tile_of(p);
    added[{j, i}].push_back(p);
  }
  std::vector<PointTiles::Tile> out;
  out.reserve(points.tiles().size() + added.size());
  const auto fresh = [&](int i, int j, PointList pts) {
    if (!pts.empty()) out.push_back(PointTiles::make_tile(i, j, std::make_shared<const PointList>(std::move(pts))));
  };
  auto next_added = added.begin();
  const auto add_before = [&](int j, int i) {  // new squares that sort before (j, i)
    for (; next_added != added.end() && next_added->first < std::make_pair(j, i); ++next_added)
      fresh(next_added->first.second, next_added->first.first, std::move(next_added->second));
  };
  for (const PointTiles::Tile& t : points.tiles()) {
    add_before(t.j, t.i);
    const bool gains = next_added != added.end() && next_added->first == std::make_pair(t.j, t.i);
    const bool touched = fate.may_touch(t.bounds);
    if (!gains && !touched) {
      out.push_back(t);  // shared with the version before
      continue;
    }
    PointList kept;
    kept.reserve(t.points->size() + (gains ? next_added->second.size() : 0));
    if (touched) sort_out(*t.points, fate.of(*t.points), kept, removed, rep);
    else kept = *t.points;
    if (gains) {
      kept.insert(kept.end(), next_added->second.begin(), next_added->second.end());
      ++next_added;
    }
    fresh(t.i, t.j, std::move(kept));
  }
  add_before(INT32_MAX, INT32_MAX);
  rep.added = edit.add.size();
  if (report) *report = rep;
  return PointTiles(std::move(out));
}

}  // namespace muons
