// Embree is used here alone: one scene of disc points per tile, vertical rays against them.
#include "muons/surface_caster.hpp"

#include <cmath>

#include <embree3/rtcore.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <limits>
#include <mutex>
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
  float x0 = 0, y0 = 0;  // the reach grid's corner (its slot's)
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

namespace {
std::atomic<uint64_t> g_epoch{1};  // advance_epoch(): what built_tiles() calls recent
}  // namespace

// Where a tile's discs reach, known before its scene is built: a cast asks only the tiles
// whose discs can cover it, and builds no scene it does not need.
struct SurfaceCaster::Slot {
  Extent at;  // centres +- radius, with a little slack; the largest disc; how many
  std::atomic<uint64_t> used{0};  // the epoch of the last cast that asked for the scene
  std::mutex building;
  std::atomic<const Tile*> ready{nullptr};  // set once the scene is committed
  std::shared_ptr<const Tile> tile;          // owns it; shared by versions whose discs here are the same
};

SurfaceCaster::SurfaceCaster(const ColumnGrid& grid, ArrayView<float> spacing, float factor)
    : device_(std::make_shared<Device>()) {
  lay_out(grid, spacing, factor, nullptr, nullptr);
}

SurfaceCaster::SurfaceCaster(const SurfaceCaster& before, const ColumnGrid& grid, ArrayView<float> spacing,
                             float factor, const std::vector<uint8_t>& rebuild)
    : device_(before.device_) {
  lay_out(grid, spacing, factor, &before, &rebuild);
}

SurfaceCaster::SurfaceCaster(const ColumnGrid& grid, ArrayView<float> spacing, float factor,
                             const std::vector<Extent>& extents)
    : device_(std::make_shared<Device>()), grid_(&grid), spacing_(spacing), factor_(factor), lattice_(grid.lattice()) {
  if (spacing.size() != grid.index_end()) throw std::invalid_argument("SurfaceCaster: one spacing per point");
  tiles_x_ = tiles_along(lattice_.nx);
  tiles_y_ = tiles_along(lattice_.ny);
  if (extents.size() != static_cast<std::size_t>(tiles_x_) * tiles_y_)
    throw std::invalid_argument("SurfaceCaster: not one ray-cast tile extent per tile");
  slots_.resize(extents.size());
  for (std::size_t t = 0; t < extents.size(); ++t) {
    // A scene is filled with exactly its columns' points: a tile's discs must be that many.
    const int ti = static_cast<int>(t % tiles_x_), tj = static_cast<int>(t / tiles_x_);
    const auto [i0, i1, j0, j1] = ColumnGrid::tile_columns(ti, tj, lattice_, kTileColumns);
    std::size_t n = 0;
    for (int j = j0; j < j1; ++j) {
      const std::size_t row = static_cast<std::size_t>(j) * lattice_.nx;
      n += grid.column(row + i1 - 1).second - grid.column(row + i0).first;
    }
    const Extent& e = extents[t];
    if (n != e.discs) throw std::invalid_argument("SurfaceCaster: a ray-cast tile's discs are not its columns' points");
    if (!n) continue;
    slots_[t] = std::make_shared<Slot>();
    slots_[t]->at = e;
    radius_ = std::max(radius_, e.radius);
  }
}

std::vector<SurfaceCaster::Extent> SurfaceCaster::extents() const {
  std::vector<Extent> out(slots_.size());
  for (std::size_t t = 0; t < slots_.size(); ++t)
    if (const Slot* s = slots_[t].get()) out[t] = s->at;
  return out;
}

void SurfaceCaster::share_built(const SurfaceCaster& same) {
  if (same.tiles_x_ != tiles_x_ || same.tiles_y_ != tiles_y_ || same.factor_ != factor_) return;
  for (std::size_t t = 0; t < slots_.size(); ++t) {
    const Slot* a = slots_[t].get();
    const Slot* b = same.slots_[t].get();
    if (a && b && b->ready.load(std::memory_order_acquire) && a->at == b->at) slots_[t] = same.slots_[t];
  }
}

SurfaceCaster::~SurfaceCaster() = default;

void SurfaceCaster::lay_out(const ColumnGrid& grid, ArrayView<float> spacing, float factor, const SurfaceCaster* before,
                            const std::vector<uint8_t>* rebuild) {
  if (spacing.size() != grid.index_end()) throw std::invalid_argument("SurfaceCaster: one spacing per point");
  grid_ = &grid;
  spacing_ = spacing;
  factor_ = factor;
  lattice_ = grid.lattice();
  tiles_x_ = tiles_along(lattice_.nx);
  tiles_y_ = tiles_along(lattice_.ny);
  slots_.assign(static_cast<std::size_t>(tiles_x_) * tiles_y_, nullptr);
  if (rebuild && rebuild->size() != slots_.size()) throw std::invalid_argument("SurfaceCaster: one rebuild flag per tile");
  std::vector<std::size_t> fresh;
  std::vector<uint8_t> warm(slots_.size(), 0);  // built in the version before: built again now
  for (int tj = 0; tj < tiles_y_; ++tj)
    for (int ti = 0; ti < tiles_x_; ++ti) {
      const std::size_t t = static_cast<std::size_t>(tj) * tiles_x_ + ti;
      const Slot* old = before && ti < before->tiles_x_ && tj < before->tiles_y_
                            ? before->slots_[static_cast<std::size_t>(tj) * before->tiles_x_ + ti].get()
                            : nullptr;
      if (before && !(*rebuild)[t]) {  // unchanged: the same tile of the version before
        if (old) slots_[t] = before->slots_[static_cast<std::size_t>(tj) * before->tiles_x_ + ti];
        continue;
      }
      warm[t] = old && old->ready.load(std::memory_order_acquire);
      fresh.push_back(t);
    }
  tbb::parallel_for(std::size_t{0}, fresh.size(), [&](std::size_t b) { slots_[fresh[b]] = extent(fresh[b]); });
  // Tiles side by side: filling a tile's discs and its reach grid is serial, Embree's build of
  // it parallel; together they keep both cores busy.
  std::vector<std::size_t> now;
  for (std::size_t t : fresh)
    if (warm[t] && slots_[t]) now.push_back(t);
  tbb::parallel_for(std::size_t{0}, now.size(), [&](std::size_t b) { scene_of(*slots_[now[b]], now[b]); });
  built_ = now.size();
  built_now_.store(0, std::memory_order_relaxed);  // counts the casts' builds from here
  radius_ = 0;
  for (const auto& s : slots_)
    if (s) radius_ = std::max(radius_, s->at.radius);
}

void SurfaceCaster::ExtentOf::add(const Point& p, float r) {
  e_.radius = std::max(e_.radius, r);
  x0_ = std::min(x0_, p.x() - r), x1_ = std::max(x1_, p.x() + r);
  y0_ = std::min(y0_, p.y() - r), y1_ = std::max(y1_, p.y() + r);
  ++e_.discs;
}

SurfaceCaster::Extent SurfaceCaster::ExtentOf::done() const {
  if (e_.discs == 0) return {};
  Extent at = e_;
  // A little slack: the cast's own rounding must never skip a tile whose disc it would hit.
  at.slack = 1e-3f + 1e-6f * std::max({std::abs(x0_), std::abs(x1_), std::abs(y0_), std::abs(y1_)});
  at.x0 = x0_ - at.slack, at.y0 = y0_ - at.slack, at.x1 = x1_ + at.slack, at.y1 = y1_ + at.slack;
  return at;
}

std::shared_ptr<SurfaceCaster::Slot> SurfaceCaster::extent(std::size_t t) const {
  const int ti = static_cast<int>(t % tiles_x_), tj = static_cast<int>(t / tiles_x_);
  const auto [i0, i1, j0, j1] = ColumnGrid::tile_columns(ti, tj, lattice_, kTileColumns);
  ExtentOf of;
  for (int j = j0; j < j1; ++j) {
    const std::size_t row = static_cast<std::size_t>(j) * lattice_.nx;
    for (uint32_t k = grid_->column(row + i0).first, e = grid_->column(row + i1 - 1).second; k < e; ++k)
      of.add(grid_->points()[k], spacing_[k] * factor_);
  }
  auto slot = std::make_shared<Slot>();
  slot->at = of.done();
  if (slot->at.discs == 0) return nullptr;
  return slot;
}

const SurfaceCaster::Tile& SurfaceCaster::scene_of(Slot& slot, std::size_t t) const {
  // Written only when the epoch moved: casts mostly read a line they share.
  const uint64_t epoch = g_epoch.load(std::memory_order_relaxed);
  if (slot.used.load(std::memory_order_relaxed) != epoch) slot.used.store(epoch, std::memory_order_relaxed);
  if (const Tile* ready = slot.ready.load(std::memory_order_acquire)) return *ready;
  std::lock_guard<std::mutex> lock(slot.building);
  if (const Tile* ready = slot.ready.load(std::memory_order_relaxed)) return *ready;  // built meanwhile
  // Isolated: while Embree's build waits for its own tasks, this thread must not pick up
  // another cast of the caller's that would wait for this very lock.
  tbb::this_task_arena::isolate([&] { slot.tile = build(slot, t); });
  slot.ready.store(slot.tile.get(), std::memory_order_release);
  built_now_.fetch_add(1, std::memory_order_relaxed);
  return *slot.tile;
}

std::vector<SurfaceCaster::BuiltTile> SurfaceCaster::built_tiles() const {
  std::vector<BuiltTile> out;
  for (std::size_t t = 0; t < slots_.size(); ++t)
    if (const Slot* s = slots_[t].get(); s && s->ready.load(std::memory_order_acquire))
      out.push_back({t, s->used.load(std::memory_order_relaxed), s->at.discs});
  return out;
}

void SurfaceCaster::release(std::size_t t) const {
  if (t >= slots_.size() || !slots_[t]) return;
  Slot& slot = *slots_[t];
  std::lock_guard<std::mutex> lock(slot.building);
  slot.ready.store(nullptr, std::memory_order_release);
  slot.tile.reset();
}

uint64_t SurfaceCaster::advance_epoch() { return g_epoch.fetch_add(1, std::memory_order_relaxed) + 1; }

std::shared_ptr<const SurfaceCaster::Tile> SurfaceCaster::build(const Slot& slot, std::size_t t) const {
  const int ti = static_cast<int>(t % tiles_x_), tj = static_cast<int>(t / tiles_x_);
  const auto [i0, i1, j0, j1] = ColumnGrid::tile_columns(ti, tj, lattice_, kTileColumns);
  auto tile = std::make_shared<Tile>();
  tile->device = device_;
  tile->scene = rtcNewScene(device_->device);
  rtcSetSceneBuildQuality(tile->scene, RTC_BUILD_QUALITY_MEDIUM);
  RTCGeometry geom = rtcNewGeometry(device_->device, RTC_GEOMETRY_TYPE_DISC_POINT);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4,
                                                        4 * sizeof(float), slot.at.discs));
  std::size_t out = 0;
  for (int j = j0; j < j1; ++j) {
    const std::size_t row = static_cast<std::size_t>(j) * lattice_.nx;
    for (uint32_t k = grid_->column(row + i0).first, e = grid_->column(row + i1 - 1).second; k < e; ++k, ++out) {
      const Point& p = grid_->points()[k];
      v[4 * out + 0] = p.x();
      v[4 * out + 1] = p.y();
      v[4 * out + 2] = p.z();
      v[4 * out + 3] = spacing_[k] * factor_;
    }
  }
  tile->cell = std::max({1.0f, (slot.at.x1 - slot.at.x0) / 64, (slot.at.y1 - slot.at.y0) / 64});
  tile->x0 = slot.at.x0, tile->y0 = slot.at.y0;
  tile->nx = std::max(1, static_cast<int>(std::ceil((slot.at.x1 - slot.at.x0) / tile->cell)));
  tile->ny = std::max(1, static_cast<int>(std::ceil((slot.at.y1 - slot.at.y0) / tile->cell)));
  tile->reach.assign(static_cast<std::size_t>(tile->nx) * tile->ny, {});
  const float slack = slot.at.slack;
  for (std::size_t q = 0; q < slot.at.discs; ++q) {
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
  return tile;
}

void SurfaceCaster::build_all() const {
  tbb::parallel_for(std::size_t{0}, slots_.size(), [&](std::size_t t) {
    if (slots_[t]) scene_of(*slots_[t], t);
  });
}

std::size_t SurfaceCaster::tiles_ready() const {
  std::size_t n = 0;
  for (const auto& s : slots_) n += s && s->ready.load(std::memory_order_acquire);
  return n;
}

std::optional<float> SurfaceCaster::surface_below(double x, double y, double z_from, double max_depth) const {
  // Embree asserts (and aborts) on rays it calls invalid: an origin beyond 1.8e18 or not a
  // number, a NaN length. No map reaches that far; such a ray hits nothing (found by fuzzing
  // AssessTerrain with x = 1e300).
  constexpr double kFarthest = 1e17;
  if (!(std::abs(x) < kFarthest && std::abs(y) < kFarthest && std::abs(z_from) < kFarthest && max_depth >= 0))
    return std::nullopt;
  if (slots_.empty()) return std::nullopt;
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
      const std::size_t index = static_cast<std::size_t>(tj) * tiles_x_ + ti;
      Slot* slot = slots_[index].get();
      if (!slot || fx < slot->at.x0 || fx > slot->at.x1 || fy < slot->at.y0 || fy > slot->at.y1) continue;
      const Tile* t = &scene_of(*slot, index);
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
