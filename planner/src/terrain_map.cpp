#include "muons/terrain_map.hpp"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <unordered_set>

#include "muons/error.hpp"

namespace muons {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// At most one point per cube of side `voxel` (the first in the list, so the result is
// deterministic); the rest are dropped.
struct Voxel {
  int64_t i, j, k;
  bool operator==(const Voxel& o) const { return i == o.i && j == o.j && k == o.k; }
};
struct VoxelHash {
  std::size_t operator()(const Voxel& v) const {
    const auto u = [](int64_t x) { return static_cast<uint64_t>(x); };  // wraps, never overflows
    return std::hash<uint64_t>()(u(v.i) * 73856093u ^ u(v.j) * 19349663u ^ u(v.k) * 83492791u);
  }
};

PointList thinned(PointList pts, float voxel) {
  std::unordered_set<Voxel, VoxelHash> seen;
  seen.reserve(pts.size());
  std::size_t kept = 0;
  for (const Point& p : pts) {
    const auto cell = [&](float v) { return static_cast<int64_t>(std::floor(v / voxel)); };
    if (seen.insert({cell(p.x()), cell(p.y()), cell(p.z())}).second) pts[kept++] = p;
  }
  pts.resize(kept);
  return pts;
}

// Refuses points that span no area (all at one spot or on one line: 5,000 copies of a point
// are not a map) or an absurd one (a stray point at 1e30 m).
void check_extent(const PointList& pts, const Bounds& b, double max_extent) {
  const double w = double(b.max.x()) - b.min.x(), h = double(b.max.y()) - b.min.y();
  char msg[300];
  if (w > max_extent || h > max_extent) {
    std::snprintf(msg, sizeof msg, "the points span %.4g x %.4g m in x and y, more than the %.0f m limit "
                  "(a stray point far away? wrong units?)", w, h, max_extent);
    throw InputError("points", msg);
  }
  // The narrowest width of the xy cloud, from its covariance (a uniform strip of width d has
  // a standard deviation of d / sqrt(12) across it).
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Point& p : pts) mean += p.head<2>().cast<double>();
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const Point& p : pts) {
    const Eigen::Vector2d d = p.head<2>().cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= static_cast<double>(pts.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const double narrow = std::sqrt(12.0 * std::max(0.0, es.eigenvalues()(0)));
  const double wide = std::sqrt(12.0 * std::max(0.0, es.eigenvalues()(1)));
  if (narrow < 0.5) {
    std::snprintf(msg, sizeof msg, "the points lie %s: %.3g x %.3g m across their principal directions, no area a "
                  "vehicle fits on", wide < 0.5 ? "at one spot" : "on a line", wide, narrow);
    throw InputError("points", msg);
  }
}

// Refuses coordinates whose float32 steps exceed a quarter of the spacing s.
void check_precision(const Bounds& b, float s) {
  const double far = std::max({std::abs(b.min.x()), std::abs(b.max.x()), std::abs(b.min.y()), std::abs(b.max.y())});
  const double ulp = far * std::pow(2.0, -23);
  if (ulp > s / 4) {
    char msg[300];
    std::snprintf(msg, sizeof msg, "coordinates reach %.4g m, where float32 steps are %.3g m, more than a quarter of "
                  "the %.3g m point spacing: subtract an offset (e.g. %.0f, %.0f) before upload, or upload LAS, whose "
                  "local origin muons keeps", far, ulp, s, std::floor(b.min.x() / 1000) * 1000, std::floor(b.min.y() / 1000) * 1000);
    throw InputError("points", msg);
  }
}

// Neighbourhoods widened beyond this many times the roughness radius measure roughness from a
// quadric (curvature removed), not a plane: at default settings, where posts are over 0.2 m apart.
constexpr float kCurvedNeighbourhood = 2.0f;

// The median of the local spacing over the points (every 16th: a fair sample).
float median_spacing(const PointList& pts, const DensityGrid& density) {
  std::vector<float> s;
  s.reserve(pts.size() / 16 + 1);
  for (std::size_t k = 0; k < pts.size(); k += 16) s.push_back(density.spacing_at(pts[k].x(), pts[k].y()));
  std::nth_element(s.begin(), s.begin() + s.size() / 2, s.end());
  return s[s.size() / 2];
}

// The points that are not stray returns. A stray is nearly alone within r in 3D, yet the
// columns around it hold a surface (three times the neighbours it lacks, at any height):
// a return above or below the ground, not a point of a sparse part of the map, whose
// columns are as empty as its neighbourhood.
PointList without_outliers(const ColumnGrid& grid, const std::function<float(const Point&)>& radius, int min_neighbours) {
  const PointList& pts = grid.points();
  std::vector<uint8_t> stray(pts.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      const Point& p = pts[k];
      const float r = radius(p);
      if (grid.has_neighbours(p, r, min_neighbours)) continue;  // almost every point: stops early
      const std::size_t column = grid.count_in_columns(p.x() - r, p.y() - r, p.x() + r, p.y() + r);
      stray[k] = column >= static_cast<std::size_t>(3 * min_neighbours);
    }
  });
  PointList kept;
  kept.reserve(pts.size());
  for (std::size_t k = 0; k < pts.size(); ++k)
    if (!stray[k]) kept.push_back(pts[k]);
  return kept;
}

}  // namespace

WorldBounds TerrainMap::world_bounds() const {
  return {bounds().min.cast<double>() + origin_, bounds().max.cast<double>() + origin_};
}

std::shared_ptr<const TerrainMap> TerrainMap::build(PointList points, const MapOptions& opt, const Eigen::Vector3d& origin) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(opt.roughness_radius > 0)) throw InputError("roughness_radius", "must be > 0");
  if (!(opt.roughness_half_height > 0)) throw InputError("roughness_half_height", "must be > 0");
  if (!(opt.disc_radius_factor > 0)) throw InputError("disc_radius_factor", "must be > 0");
  if (!(opt.thin_voxel >= 0) || !std::isfinite(opt.thin_voxel)) throw InputError("thin_voxel", "must be a finite number >= 0");
  if (!(opt.max_extent > 0)) throw InputError("max_extent", "must be > 0");
  if (points.size() < std::max<std::size_t>(opt.min_points, 3))
    throw InputError("points", "too few points: " + std::to_string(points.size()) + " (need at least " +
                                   std::to_string(std::max<std::size_t>(opt.min_points, 3)) + ")");
  for (const Point& p : points)
    if (!p.allFinite()) throw InputError("points", "non-finite coordinates in the map");

  std::unique_ptr<tbb::global_control> limit;
  if (opt.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, opt.threads);

  auto map = std::shared_ptr<TerrainMap>(new TerrainMap());
  if (!origin.allFinite()) throw InputError("origin", "must be finite");
  map->origin_ = origin;
  MapStats& st = map->stats_;
  {
    Bounds b{points[0], points[0]};
    for (const Point& p : points) {
      b.min = b.min.cwiseMin(p);
      b.max = b.max.cwiseMax(p);
    }
    check_extent(points, b, opt.max_extent);
    map->density_ = DensityGrid(points, b);
    check_precision(b, median_spacing(points, map->density_));  // before voxel indices are computed
    // Thinning only where the map is denser than the voxel (a lidar map filtered at 0.1 m
    // has nothing to thin), then counting again.
    if (opt.thin_voxel > 0 && map->density_.min_spacing() < 1.5f * opt.thin_voxel) {
      const std::size_t before = points.size();
      points = thinned(std::move(points), opt.thin_voxel);
      st.thinned = before - points.size();
      map->density_ = DensityGrid(points, b);
    }
    st.spacing = median_spacing(points, map->density_);
  }
  // Neighbourhoods widen where the map is sparse: at least density_radius_factor x the local
  // spacing. The column grid is sized for the typical (median) one.
  st.roughness_radius = std::max(opt.roughness_radius, opt.density_radius_factor * st.spacing);
  const DensityGrid& density = map->density_;
  const auto radius_at = [&](const Point& p) {
    return std::max(opt.roughness_radius, opt.density_radius_factor * density.spacing_at(p.x(), p.y()));
  };
  map->grid_ = ColumnGrid(std::move(points), st.roughness_radius);
  if (opt.remove_outliers) {
    PointList kept = without_outliers(map->grid_, radius_at, opt.outlier_min_neighbours);
    st.outliers_removed = map->grid_.size() - kept.size();
    if (st.outliers_removed > 0) map->grid_ = ColumnGrid(std::move(kept), st.roughness_radius);
  }
  st.points = map->grid_.size();
  st.bounds = map->grid_.bounds();
  st.index_ms = ms_since(t0);

  // Per-point normal (plane fit over the cylinder neighbourhood) and roughness: the largest
  // step between any two of those neighbours measured along the normal.
  const auto t1 = std::chrono::steady_clock::now();
  const ColumnGrid& grid = map->grid_;
  const PointList& pts = grid.points();
  map->normals_.assign(pts.size(), Point(0, 0, 1));
  map->roughness_.assign(pts.size(), 0.0f);
  std::vector<float> local(pts.size());  // each point's local spacing, for its neighbourhood and its disc
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 4096), [&](const tbb::blocked_range<std::size_t>& range) {
    for (std::size_t k = range.begin(); k != range.end(); ++k) local[k] = density.spacing_at(pts[k].x(), pts[k].y());
  });
  std::atomic<std::size_t> isolated{0};
  const float hh = opt.roughness_half_height;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, grid.column_count(), 256),
                    [&](const tbb::blocked_range<std::size_t>& range) {
    std::vector<uint32_t> nb;
    std::size_t lonely = 0;
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const auto [b, e] = grid.column(c);
      for (uint32_t k = b; k < e; ++k) {
        const Point& p = pts[k];
        nb.clear();
        const float r = std::max(opt.roughness_radius, opt.density_radius_factor * local[k]);
        grid.for_each_in_cylinder(p, r, hh, [&](uint32_t q) { nb.push_back(q); });
        if (nb.size() < 3) {
          ++lonely;
          continue;
        }
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        Eigen::Matrix3f sq = Eigen::Matrix3f::Zero();
        for (uint32_t q : nb) {
          const Eigen::Vector3f d = pts[q] - p;
          sum += d;
          sq.noalias() += d * d.transpose();
        }
        const float n = static_cast<float>(nb.size());
        const Eigen::Vector3f mean = sum / n;
        const Eigen::Matrix3f cov = sq / n - mean * mean.transpose();
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> es;
        es.computeDirect(cov);
        Eigen::Vector3f normal = es.eigenvectors().col(0);
        if (normal.z() < 0) normal = -normal;
        float lo = 0, hi = 0;
        if (r > kCurvedNeighbourhood * opt.roughness_radius && nb.size() >= 10) {
          // A neighbourhood widened for a sparse map (a DTM's 2 m posts: 5 m) spans the
          // terrain's own curvature, which is shape (TA's plane fit judges it), not roughness:
          // the step is measured from a quadric fitted along the normal instead of the plane.
          const Eigen::Vector3f t1 = es.eigenvectors().col(2), t2 = normal.cross(t1);
          Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
          Eigen::Matrix<double, 6, 1> rhs = Eigen::Matrix<double, 6, 1>::Zero();
          const auto basis = [&](const Eigen::Vector3f& d) {
            const double u = t1.dot(d), v = t2.dot(d);
            Eigen::Matrix<double, 6, 1> phi;
            phi << 1, u, v, u * u, u * v, v * v;
            return phi;
          };
          for (uint32_t q : nb) {
            const Eigen::Vector3f d = pts[q] - p;
            const Eigen::Matrix<double, 6, 1> phi = basis(d);
            a.noalias() += phi * phi.transpose();
            rhs += phi * static_cast<double>(normal.dot(d));
          }
          const Eigen::Matrix<double, 6, 1> coef = a.ldlt().solve(rhs);
          bool first = true;
          for (uint32_t q : nb) {
            const Eigen::Vector3f d = pts[q] - p;
            const float s = static_cast<float>(normal.dot(d) - basis(d).dot(coef));
            lo = first ? s : std::min(lo, s);
            hi = first ? s : std::max(hi, s);
            first = false;
          }
        } else {
          for (uint32_t q : nb) {
            const float s = normal.dot(pts[q] - p);
            lo = std::min(lo, s);
            hi = std::max(hi, s);
          }
        }
        map->normals_[k] = normal;
        map->roughness_[k] = hi - lo;
      }
    }
    isolated += lonely;
  });
  st.isolated_points = isolated;
  st.normals_ms = ms_since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  // Each disc covers the gap to its neighbours at its own local spacing.
  for (float& s : local) s *= opt.disc_radius_factor;
  map->caster_ = std::make_unique<SurfaceCaster>(pts, local);
  st.embree_ms = ms_since(t2);
  st.total_ms = ms_since(t0);
  return map;
}

std::optional<double> TerrainMap::surface_z(double x, double y, std::optional<double> z_from) const {
  const double top = bounds().max.z() + 1.0;
  const double from = z_from ? *z_from : top;
  auto z = caster_->surface_below(x, y, from, from - bounds().min.z() + 1.0);
  if (!z) return std::nullopt;
  return *z;
}

std::vector<SurfaceSample> TerrainMap::profile(double ax, double ay, double bx, double by, double step,
                                               double max_rise, std::optional<double> z_from) const {
  if (!(step > 0)) throw InputError("step", "must be > 0");
  const double len = std::hypot(bx - ax, by - ay);
  const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
  std::vector<SurfaceSample> out;
  out.reserve(n + 1);
  std::optional<double> prev = z_from;
  int since_hit = 0;  // steps since the last sample that found the surface
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    SurfaceSample s{ax + t * (bx - ax), ay + t * (by - ay), std::nullopt};
    s.z = prev ? surface_z(s.x, s.y, *prev + max_rise * std::max(1, since_hit)) : surface_z(s.x, s.y);
    if (s.z) {
      prev = s.z;
      since_hit = 1;
    } else {
      ++since_hit;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace muons
