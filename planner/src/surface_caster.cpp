// Embree is used here alone: one scene of disc points per tile, vertical rays against them.
#include "muons/surface_caster.hpp"

#include <cmath>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace muons {
namespace {
// EMBREE_CURVE_SELF_INTERSECTION_AVOIDANCE_FACTOR: discs nearer the origin than this many radii are skipped.
constexpr double kSelfIntersection = 2.0;
}  // namespace

struct SurfaceCaster::Device {
  RTCDevice device = nullptr;
  Device() : device(rtcNewDevice(nullptr)) {
    if (!device) throw std::runtime_error("Embree: cannot create a device (error " +
                                          std::to_string(rtcGetDeviceError(nullptr)) + ")");
  }
  ~Device() { rtcReleaseDevice(device); }
};

struct SurfaceCaster::Tile {
  std::shared_ptr<Device> device;  // outlives the scene
  RTCScene scene = nullptr;
  float x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // where its discs reach (centres +- radius)
  float radius = 0;                      // its largest disc
  // The tops of the discs that reach each cell of a coarse grid over (x0, y0)-(x1, y1), and
  // the largest radius among them: where a cast starts higher above every disc than Embree's
  // blind stretch, one ray is enough (see surface_below).
  struct Reach {
    float top = -std::numeric_limits<float>::infinity(), radius = 0;
  };
  float cell = 1;
  int nx = 0, ny = 0;
  std::vector<Reach> reach;
  const Reach& reach_at(float x, float y) const {
    const int i = std::clamp(static_cast<int>((x - x0) / cell), 0, nx - 1);
    const int j = std::clamp(static_cast<int>((y - y0) / cell), 0, ny - 1);
    return reach[static_cast<std::size_t>(j) * nx + i];
  }
  ~Tile() {
    if (scene) rtcReleaseScene(scene);
  }
};

SurfaceCaster::SurfaceCaster(const ColumnGrid& grid, ArrayView<float> spacing, float factor) {
  build_tiles(grid, spacing, factor, nullptr, nullptr);
}

SurfaceCaster::SurfaceCaster(const SurfaceCaster& before, const ColumnGrid& grid, ArrayView<float> spacing,
                             float factor, const std::vector<uint8_t>& rebuild) {
  build_tiles(grid, spacing, factor, &before, &rebuild);
}

SurfaceCaster::~SurfaceCaster() = default;

void SurfaceCaster::build_tiles(const ColumnGrid& grid, ArrayView<float> spacing, float factor,
                                const SurfaceCaster* before, const std::vector<uint8_t>* rebuild) {
  if (spacing.size() != grid.index_end()) throw std::invalid_argument("SurfaceCaster: one spacing per point");
  device_ = before ? before->device_ : std::make_shared<Device>();
  lattice_ = grid.lattice();
  tiles_x_ = tiles_along(lattice_.nx);
  tiles_y_ = tiles_along(lattice_.ny);
  tiles_.assign(static_cast<std::size_t>(tiles_x_) * tiles_y_, nullptr);
  if (rebuild && rebuild->size() != tiles_.size()) throw std::invalid_argument("SurfaceCaster: one rebuild flag per tile");
  std::vector<std::size_t> to_build;
  for (int tj = 0; tj < tiles_y_; ++tj)
    for (int ti = 0; ti < tiles_x_; ++ti) {
      const std::size_t t = static_cast<std::size_t>(tj) * tiles_x_ + ti;
      if (before && !(*rebuild)[t]) {  // unchanged: the same tile of the version before
        if (ti < before->tiles_x_ && tj < before->tiles_y_)
          tiles_[t] = before->tiles_[static_cast<std::size_t>(tj) * before->tiles_x_ + ti];
        continue;
      }
      to_build.push_back(t);
    }
  // Tiles side by side: filling a tile's discs and its reach grid is serial, Embree's build of
  // it parallel; together they keep both cores busy. Each tile's scene is its own.
  tbb::parallel_for(std::size_t{0}, to_build.size(), [&](std::size_t b) {
    const std::size_t t = to_build[b];
    const int ti = static_cast<int>(t % tiles_x_), tj = static_cast<int>(t / tiles_x_);
    const auto [i0, i1, j0, j1] = ColumnGrid::tile_columns(ti, tj, lattice_, kTileColumns);
    std::size_t n = 0;
    for (int j = j0; j < j1; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * lattice_.nx;
      n += grid.column(row + i1 - 1).second - grid.column(row + i0).first;
    }
    if (n == 0) return;
    auto tile = std::make_shared<Tile>();
    tile->device = device_;
    tile->scene = rtcNewScene(device_->device);
    rtcSetSceneBuildQuality(tile->scene, RTC_BUILD_QUALITY_MEDIUM);
    RTCGeometry geom = rtcNewGeometry(device_->device, RTC_GEOMETRY_TYPE_DISC_POINT);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                          4 * sizeof(float), n));
    float x0 = std::numeric_limits<float>::max(), y0 = x0, x1 = -x0, y1 = -x0;
    std::size_t out = 0;
    for (int j = j0; j < j1; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * lattice_.nx;
      for (uint32_t k = grid.column(row + i0).first, e = grid.column(row + i1 - 1).second; k < e; ++k, ++out) {
        const Point& p = grid.points()[k];
        v[4 * out + 0] = p.x();
        v[4 * out + 1] = p.y();
        v[4 * out + 2] = p.z();
        const float r = spacing[k] * factor;
        v[4 * out + 3] = r;
        tile->radius = std::max(tile->radius, r);
        x0 = std::min(x0, p.x() - r), x1 = std::max(x1, p.x() + r);
        y0 = std::min(y0, p.y() - r), y1 = std::max(y1, p.y() + r);
      }
    }
    // A little slack: the cast's own rounding must never skip a tile whose disc it would hit.
    const float slack = 1e-3f + 1e-6f * std::max({std::abs(x0), std::abs(x1), std::abs(y0), std::abs(y1)});
    tile->x0 = x0 - slack, tile->y0 = y0 - slack, tile->x1 = x1 + slack, tile->y1 = y1 + slack;
    tile->cell = std::max({1.0f, (tile->x1 - tile->x0) / 64, (tile->y1 - tile->y0) / 64});
    tile->nx = std::max(1, static_cast<int>(std::ceil((tile->x1 - tile->x0) / tile->cell)));
    tile->ny = std::max(1, static_cast<int>(std::ceil((tile->y1 - tile->y0) / tile->cell)));
    tile->reach.assign(static_cast<std::size_t>(tile->nx) * tile->ny, {});
    for (std::size_t q = 0; q < n; ++q) {
      const float px = v[4 * q], py = v[4 * q + 1], pz = v[4 * q + 2], r = v[4 * q + 3];
      const auto cell_of = [&](float u, float origin, int count) {
        return std::clamp(static_cast<int>((u - origin) / tile->cell), 0, count - 1);
      };
      const int ia = cell_of(px - r - slack, tile->x0, tile->nx), ib = cell_of(px + r + slack, tile->x0, tile->nx);
      const int ja = cell_of(py - r - slack, tile->y0, tile->ny), jb = cell_of(py + r + slack, tile->y0, tile->ny);
      for (int j = ja; j <= jb; ++j)
        for (int i = ia; i <= ib; ++i) {
          Tile::Reach& c = tile->reach[static_cast<std::size_t>(j) * tile->nx + i];
          c.top = std::max(c.top, pz);
          c.radius = std::max(c.radius, r);
        }
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(tile->scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(tile->scene);
    if (rtcGetDeviceError(device_->device) != RTC_ERROR_NONE) throw std::runtime_error("Embree: scene build failed");
    tiles_[t] = std::move(tile);
  });
  built_ = 0;
  for (std::size_t t : to_build) built_ += tiles_[t] != nullptr;
  radius_ = 0;
  for (const auto& t : tiles_)
    if (t) radius_ = std::max(radius_, t->radius);
}

std::optional<float> SurfaceCaster::surface_below(double x, double y, double z_from, double max_depth) const {
  // Embree asserts (and aborts) on rays it calls invalid: an origin beyond 1.8e18 or not a
  // number, a NaN length. No map reaches that far; such a ray hits nothing (found by fuzzing
  // AssessTerrain with x = 1e300).
  constexpr double kFarthest = 1e17;
  if (!(std::abs(x) < kFarthest && std::abs(y) < kFarthest && std::abs(z_from) < kFarthest && max_depth >= 0))
    return std::nullopt;
  if (tiles_.empty()) return std::nullopt;
  // The tiles whose discs may cover (x, y): the one it lies in and, near its sides, neighbours.
  const double tile = static_cast<double>(lattice_.cell) * kTileColumns;
  const auto range = [&](double v, double origin, int n, int& lo, int& hi) {
    lo = static_cast<int>(std::clamp(std::floor((v - radius_ - origin) / tile) - 1, 0.0, n - 1.0));
    hi = static_cast<int>(std::clamp(std::floor((v + radius_ - origin) / tile) + 1, 0.0, n - 1.0));
  };
  int ti0, ti1, tj0, tj1;
  range(x, lattice_.x0, tiles_x_, ti0, ti1);
  range(y, lattice_.y0, tiles_y_, tj0, tj1);
  const float fx = static_cast<float>(x), fy = static_cast<float>(y);
  double best = max_depth;
  bool hit = false;
  const auto cast = [&](RTCScene scene, float org_z, float tnear, float tfar) -> std::optional<float> {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    rh.ray.org_x = fx;
    rh.ray.org_y = fy;
    rh.ray.org_z = org_z;
    rh.ray.dir_x = 0.0f;
    rh.ray.dir_y = 0.0f;
    rh.ray.dir_z = -1.0f;
    rh.ray.tnear = tnear;
    rh.ray.tfar = tfar;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.flags = 0;
    rh.ray.time = 0.0f;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    return rh.ray.tfar;
  };
  for (int tj = tj0; tj <= tj1; ++tj)
    for (int ti = ti0; ti <= ti1; ++ti) {
      const Tile* t = tiles_[static_cast<std::size_t>(tj) * tiles_x_ + ti].get();
      if (!t || fx < t->x0 || fx > t->x1 || fy < t->y0 || fy > t->y1) continue;
      if (const auto d = cast(t->scene, static_cast<float>(z_from), 0.0f, static_cast<float>(best))) {
        best = *d;
        hit = true;
      }
      // Embree ignores a disc closer to the ray's origin than twice its radius (its
      // self-intersection avoidance, on in Debian's build): a DTM's 2 m discs under a cast from
      // 1 m above read as a hole. The stretch just below the origin is cast again from high
      // enough above; a hit there is nearer than any the first cast found.
      const Tile::Reach& near = t->reach_at(fx, fy);
      const double zone = kSelfIntersection * near.radius * 1.001 + 1e-4;
      if (z_from - zone > static_cast<double>(near.top)) continue;  // no disc top in the blind stretch
      const float org = static_cast<float>(z_from + zone);
      const double above = static_cast<double>(org) - z_from;  // the origin's own rounding
      // Short of the first hit by a few float steps: the same disc found again (in other
      // rounding) must not replace it, so a cast that needed no second look keeps its bits.
      const double margin = 8.0 * std::numeric_limits<float>::epsilon() * (std::abs(z_from) + zone) + 1e-6;
      const double stretch = std::min(best - margin, zone);
      if (stretch <= 0) continue;
      if (const auto d = cast(t->scene, org, static_cast<float>(above), static_cast<float>(above + stretch))) {
        best = std::max(0.0, *d - above);
        hit = true;
      }
    }
  if (!hit) return std::nullopt;
  return static_cast<float>(z_from - best);
}

}  // namespace muons
