#include "map_ingest.hpp"

#include <sys/mman.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <cstdio>
#include <functional>
#include <string>
#include <tuple>
#include <unordered_map>

#include "muons/error.hpp"

namespace muons::ingest {
namespace {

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

// Neighbourhoods widened beyond this many times the roughness radius measure roughness from a
// smooth surface (the terrain's shape removed), not a plane: at default settings, where posts
// are over 0.2 m apart.
constexpr float kCurvedNeighbourhood = 2.0f;
// On such neighbourhoods a step is measured between a point and its direct neighbours: those
// within this share of the radius (1.25 local spacings at the default 2.5).
constexpr float kStepReach = 0.5f;

// The steps along `normal` from p to its neighbours within `reach`, less a polynomial surface
// over the whole neighbourhood (cubic where it holds 15 points or more, else quadric): what the
// map resolves of the terrain's shape (a DTM's 2 m posts span mounds) is not roughness.
template <int kTerms>
std::pair<float, float> steps_from_surface(ArrayView<Point> pts, const Point& p, const std::vector<uint32_t>& nb,
                                           const Eigen::Vector3f& normal, const Eigen::Vector3f& t1, float r,
                                           float reach) {
  using Vec = Eigen::Matrix<double, kTerms, 1>;
  const Eigen::Vector3f t2 = normal.cross(t1);
  const auto basis = [&](const Eigen::Vector3f& d) {
    const double u = t1.dot(d) / r, v = t2.dot(d) / r;  // scaled: a well-conditioned system
    Vec phi;
    if constexpr (kTerms == 10) phi << 1, u, v, u * u, u * v, v * v, u * u * u, u * u * v, u * v * v, v * v * v;
    else phi << 1, u, v, u * u, u * v, v * v;
    return phi;
  };
  Eigen::Matrix<double, kTerms, kTerms> a = Eigen::Matrix<double, kTerms, kTerms>::Zero();
  Vec rhs = Vec::Zero();
  for (uint32_t q : nb) {
    const Eigen::Vector3f d = pts[q] - p;
    const Vec phi = basis(d);
    a.noalias() += phi * phi.transpose();
    rhs += phi * static_cast<double>(normal.dot(d));
  }
  const Vec coef = a.ldlt().solve(rhs);
  float lo = 0, hi = 0;
  bool first = true;
  for (uint32_t q : nb) {
    const Eigen::Vector3f d = pts[q] - p;
    if (d.head<2>().squaredNorm() > reach * reach) continue;
    const float s = static_cast<float>(normal.dot(d) - basis(d).dot(coef));
    lo = first ? s : std::min(lo, s);
    hi = first ? s : std::max(hi, s);
    first = false;
  }
  return {lo, hi};
}

}  // namespace

void advise_huge_pages(const void* data, std::size_t bytes) {
  constexpr std::size_t kHuge = 2u << 20;
  if (bytes < 4 * kHuge) return;
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // a hint: failure is harmless
}

void check_input(std::size_t points, const MapOptions& opt) {
  if (!(opt.roughness_radius > 0)) throw InputError("roughness_radius", "must be > 0");
  if (!(opt.roughness_half_height > 0)) throw InputError("roughness_half_height", "must be > 0");
  if (!(opt.disc_radius_factor > 0)) throw InputError("disc_radius_factor", "must be > 0");
  if (!(opt.thin_voxel >= 0) || !std::isfinite(opt.thin_voxel)) throw InputError("thin_voxel", "must be a finite number >= 0");
  if (!(opt.max_extent > 0)) throw InputError("max_extent", "must be > 0");
  if (points < std::max<std::size_t>(opt.min_points, 3))
    throw InputError("points", "too few points: " + std::to_string(points) + " (need at least " +
                                   std::to_string(std::max<std::size_t>(opt.min_points, 3)) + ")");
}

namespace {

// One pass over the points for everything check_points asks: finite, bounds, and the xy
// moments (about the first point, so that UTM-sized coordinates keep their precision).
struct Survey {
  bool finite = true, any = false;
  Bounds bounds;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d squares = Eigen::Matrix2d::Zero();
};

Survey survey(const PointList& pts) {
  const Eigen::Vector2d p0 = pts[0].head<2>().cast<double>();
  // Deterministic: the same chunks joined in the same order on any number of threads.
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, pts.size(), 1 << 16), Survey{},
      [&](const tbb::blocked_range<std::size_t>& r, Survey s) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
          const Point& p = pts[k];
          if (!p.allFinite()) {
            s.finite = false;
            continue;
          }
          s.bounds = s.any ? Bounds{s.bounds.min.cwiseMin(p), s.bounds.max.cwiseMax(p)} : Bounds{p, p};
          s.any = true;
          const Eigen::Vector2d d = p.head<2>().cast<double>() - p0;
          s.sum += d;
          s.squares.noalias() += d * d.transpose();
        }
        return s;
      },
      [](Survey a, const Survey& b) {
        a.finite = a.finite && b.finite;
        if (!b.any) return a;
        a.bounds = a.any ? Bounds{a.bounds.min.cwiseMin(b.bounds.min), a.bounds.max.cwiseMax(b.bounds.max)} : b.bounds;
        a.any = true;
        a.sum += b.sum;
        a.squares += b.squares;
        return a;
      });
}

// The same from the squares' own moments (about their corners, moved to the first's).
Survey survey(const PointTiles& pts) {
  Survey s;
  const Eigen::Vector2d p0 = pts.tiles().front().corner();
  for (const PointTiles::Tile& t : pts.tiles()) {
    const double n = static_cast<double>(t.points->size());
    const Eigen::Vector2d c = t.corner() - p0;
    s.bounds = s.any ? Bounds{s.bounds.min.cwiseMin(t.bounds.min), s.bounds.max.cwiseMax(t.bounds.max)} : t.bounds;
    s.any = true;
    s.sum += t.sum + n * c;
    s.squares += t.squares + c * t.sum.transpose() + t.sum * c.transpose() + n * c * c.transpose();
  }
  return s;
}

Bounds judge(const Survey& s, std::size_t count, double max_extent);

}  // namespace

Bounds check_points(const PointList& pts, double max_extent) { return judge(survey(pts), pts.size(), max_extent); }

Bounds check_points(const PointTiles& pts, double max_extent) {
  if (pts.empty()) throw InputError("points", "the map has no points");
  return judge(survey(pts), pts.size(), max_extent);
}

namespace {

Bounds judge(const Survey& s, std::size_t count, double max_extent) {
  if (!s.finite) throw InputError("points", "non-finite coordinates in the map");
  const Bounds& b = s.bounds;
  // No area (all at one spot or on one line: 5,000 copies of a point are not a map), or an
  // absurd one (a stray point at 1e30 m).
  const double w = double(b.max.x()) - b.min.x(), h = double(b.max.y()) - b.min.y();
  char msg[300];
  if (w > max_extent || h > max_extent) {
    std::snprintf(msg, sizeof msg, "the points span %.4g x %.4g m in x and y, more than the %.0f m limit "
                  "(a stray point far away? wrong units?)", w, h, max_extent);
    throw InputError("points", msg);
  }
  // The narrowest width of the xy cloud, from its covariance (a uniform strip of width d has
  // a standard deviation of d / sqrt(12) across it).
  const double n = static_cast<double>(count);
  const Eigen::Vector2d mean = s.sum / n;
  const Eigen::Matrix2d cov = s.squares / n - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  const double narrow = std::sqrt(12.0 * std::max(0.0, es.eigenvalues()(0)));
  const double wide = std::sqrt(12.0 * std::max(0.0, es.eigenvalues()(1)));
  if (narrow < 0.5) {
    std::snprintf(msg, sizeof msg, "the points lie %s: %.3g x %.3g m across their principal directions, no area a "
                  "vehicle fits on", wide < 0.5 ? "at one spot" : "on a line", wide, narrow);
    throw InputError("points", msg);
  }
  return b;
}

}  // namespace

PointList thinned(PointList pts, float voxel) {
  std::unordered_map<Voxel, uint32_t, VoxelHash> slot;  // voxel -> its point in pts[0, kept)
  slot.reserve(pts.size());
  std::size_t kept = 0;
  for (std::size_t k = 0; k < pts.size(); ++k) {
    const Point p = pts[k];
    const auto cell = [&](float v) { return static_cast<int64_t>(std::floor(v / voxel)); };
    const auto [it, fresh] = slot.try_emplace({cell(p.x()), cell(p.y()), cell(p.z())}, static_cast<uint32_t>(kept));
    if (fresh) pts[kept++] = p;
    else if (ColumnGrid::below(p, pts[it->second])) pts[it->second] = p;  // the voxel's lowest, whatever the order
  }
  pts.resize(kept);
  return pts;
}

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

bool thins(const MapOptions& opt, const DensityGrid& density) {
  return opt.thin_voxel > 0 && density.min_spacing() < 1.5f * opt.thin_voxel;
}

// A stray is nearly alone within r in 3D, yet the columns around it hold a surface (three
// times the neighbours it lacks, at any height): a return above or below the ground, not a
// point of a sparse part of the map, whose columns are as empty as its neighbourhood.
bool is_stray(const ColumnGrid& grid, const Point& p, float r, int min_neighbours) {
  if (grid.has_neighbours(p, r, min_neighbours)) return false;  // almost every point: stops early
  const std::size_t column = grid.count_in_columns(p.x() - r, p.y() - r, p.x() + r, p.y() + r);
  return column >= static_cast<std::size_t>(3 * min_neighbours);
}

namespace {

// A point's normal and roughness from its neighbours `nb` within r.
PointShape shape_from(ArrayView<Point> pts, const Point& p, const std::vector<uint32_t>& nb, float r, const MapOptions& opt) {
  PointShape out;
  if (nb.size() < 3) {
    out.isolated = true;
    return out;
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
    // A neighbourhood widened for a sparse map (a DTM's 2 m posts: 5 m) spans the terrain's
    // own shape, which TA's plane fit judges: the steps are those between a point and its
    // direct neighbours, above what a smooth surface over the neighbourhood explains.
    const Eigen::Vector3f t1 = es.eigenvectors().col(2);
    std::tie(lo, hi) = nb.size() >= 15 ? steps_from_surface<10>(pts, p, nb, normal, t1, r, kStepReach * r)
                                       : steps_from_surface<6>(pts, p, nb, normal, t1, r, kStepReach * r);
  } else {
    for (uint32_t q : nb) {
      const float s = normal.dot(pts[q] - p);
      lo = std::min(lo, s);
      hi = std::max(hi, s);
    }
  }
  out.normal = normal;
  out.roughness = hi - lo;
  return out;
}

}  // namespace

std::size_t shape_column(const ColumnGrid& grid, std::size_t c, const DensityGrid& density, const MapOptions& opt,
                         ColumnScratch& s, const ColumnOut& out) {
  const auto [b, e] = grid.column(c);
  if (b == e) return 0;
  const ArrayView<Point> pts = grid.points();
  const float hh = opt.roughness_half_height;
  // The box every point's cylinder lies in, from the same float expressions as each point's.
  s.radius.resize(e - b);
  float x0 = std::numeric_limits<float>::max(), y0 = x0, z0 = x0, x1 = -x0, y1 = -x0, z1 = -x0;
  for (uint32_t k = b; k < e; ++k) {
    const Point& p = pts[k];
    out.local_spacing[k] = density.spacing_at(p.x(), p.y());
    const float r = s.radius[k - b] = radius_at(opt, out.local_spacing[k]);
    x0 = std::min(x0, p.x() - r), x1 = std::max(x1, p.x() + r);
    y0 = std::min(y0, p.y() - r), y1 = std::max(y1, p.y() + r);
    z0 = std::min(z0, p.z() - hh), z1 = std::max(z1, p.z() + hh);
  }
  // Its points once for the column: each point's neighbours are those that pass its own
  // cylinder's tests, in the order its own query would visit them (columns row by row, z up):
  // a column outside a point's own range holds no point inside its box.
  s.candidates.clear();
  grid.for_each_in_box(x0, y0, x1, y1, z0, z1, [&](uint32_t q) { s.candidates.push_back(q); });
  const std::size_t m = s.candidates.size();
  s.cx.resize(m), s.cy.resize(m), s.cz.resize(m), s.passed.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    const Point& n = pts[s.candidates[i]];
    s.cx[i] = n.x(), s.cy[i] = n.y(), s.cz[i] = n.z();
  }
  std::size_t isolated = 0;
  for (uint32_t k = b; k < e; ++k) {
    const Point& p = pts[k];
    const float r = s.radius[k - b], r2 = r * r;
    const float bx0 = p.x() - r, bx1 = p.x() + r, by0 = p.y() - r, by1 = p.y() + r, bz0 = p.z() - hh, bz1 = p.z() + hh;
    // Every candidate tested without a branch (which ones pass is data, not a pattern the CPU
    // can guess); the passing ones kept in their order.
    std::size_t found = 0;
    for (std::size_t i = 0; i < m; ++i) {
      const float x = s.cx[i], y = s.cy[i], z = s.cz[i];
      const float dx = x - p.x(), dy = y - p.y();
      const bool in = (z >= bz0) & (z <= bz1) & (x >= bx0) & (x <= bx1) & (y >= by0) & (y <= by1) &
                      (dx * dx + dy * dy <= r2);
      s.passed[found] = s.candidates[i];
      found += in;
    }
    s.nb.assign(s.passed.begin(), s.passed.begin() + found);
    const PointShape shape = shape_from(pts, p, s.nb, r, opt);
    out.normals[k] = shape.normal;
    out.roughness[k] = shape.roughness;
    out.isolated[k] = shape.isolated;
    isolated += shape.isolated;
  }
  return isolated;
}

}  // namespace muons::ingest
