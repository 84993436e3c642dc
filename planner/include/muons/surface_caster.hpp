#pragma once
// Ray casts against the map's points through Embree: each point is a horizontal-facing
// disc (RTC_GEOMETRY_TYPE_DISC_POINT) whose radius covers the gap to its neighbours, so the
// discs together form the terrain surface. One Embree scene per tile of columns (a square of
// kTileColumns x kTileColumns columns), so that an update of the map rebuilds the
// tiles it touches and shares the others with the version before it. A tile's scene is built
// on the first cast that needs it (a plan pays for the ground its search covers, a large map
// for no more than is used), and an update builds again at once the changed tiles that were
// built before. A cast asks only the tiles whose discs can reach it; the hit is the same as
// one scene of all discs would give, whichever tiles are built. Thread-safe. The grid and the
// spacing must outlive the caster (TerrainMap owns all three).
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "muons/column_grid.hpp"
#include "muons/geometry.hpp"

namespace muons {

class SurfaceCaster {
 public:
  // A quarter of the grid's tiles (16 m at 0.25 m columns): an update rebuilds scenes for
  // about the area it changed, while the grid's tiles stay few (memory mappings).
  static constexpr int kTileColumns = ColumnGrid::kTileColumns / 2;
  static int tiles_along(int columns) { return (columns + kTileColumns - 1) / kTileColumns; }

  // A disc of radius spacing[k] x factor at each point k of the grid.
  SurfaceCaster(const ColumnGrid& grid, ArrayView<float> spacing, float factor);
  // `before`'s scenes for the tiles whose points and radii did not change (rebuild[t] == 0,
  // t = tj * tiles_x + ti on this grid's tiles), new ones for the rest.
  SurfaceCaster(const SurfaceCaster& before, const ColumnGrid& grid, ArrayView<float> spacing, float factor,
                const std::vector<uint8_t>& rebuild);
  // Where each tile's discs reach, kept with a saved map so that opening it reads no point.
  struct Extent {
    float x0 = 0, y0 = 0, x1 = 0, y1 = 0, slack = 0, radius = 0;
    uint64_t discs = 0;  // 0: the tile holds no point
    bool operator==(const Extent& o) const {
      return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1 && slack == o.slack && radius == o.radius && discs == o.discs;
    }
  };
  // A tile's Extent from its discs given one by one, in any order (a tiled build's, tile by tile).
  class ExtentOf {
   public:
    void add(const Point& p, float radius);
    Extent done() const;  // discs == 0 when none was added

   private:
    Extent e_;
    float x0_ = std::numeric_limits<float>::max(), y0_ = x0_, x1_ = -x0_, y1_ = -x0_;
  };
  std::vector<Extent> extents() const;  // one per tile, tj * tiles_x + ti
  float disc_factor() const { return factor_; }
  // Shares `same`'s built scenes for the tiles whose extents are this caster's: `same` must be a
  // caster of the same points and spacing (the map in memory that a saved map was written from).
  void share_built(const SurfaceCaster& same);
  // No scene built and no point read: `extents` as extents() gave them for this grid and
  // spacing (throws std::invalid_argument when their count or a tile's discs do not fit the grid).
  SurfaceCaster(const ColumnGrid& grid, ArrayView<float> spacing, float factor, const std::vector<Extent>& extents);
  ~SurfaceCaster();
  SurfaceCaster(const SurfaceCaster&) = delete;
  SurfaceCaster& operator=(const SurfaceCaster&) = delete;

  // The first surface hit by a ray cast straight down from (x, y, z_from), no further
  // than max_depth below it; nullopt if the ray hits nothing.
  std::optional<float> surface_below(double x, double y, double z_from, double max_depth) const;

  // Every tile's scene now (a caller about to cast everywhere, or timing the whole cost).
  void build_all() const;

  // Memory within a budget (a server's --max-loaded-points): the tiles with a scene, each with
  // its discs and the epoch of the last cast that used it (epochs advance by advance_epoch(),
  // one counter for the process), and dropping a tile's scene, built again by the next cast
  // that needs it. release() must not race a cast of this caster or of one sharing the tile
  // (the versions of a map before and after it, the map it was saved from): the caller knows
  // that none runs.
  struct BuiltTile {
    std::size_t tile;
    uint64_t used, discs;
  };
  std::vector<BuiltTile> built_tiles() const;
  void release(std::size_t t) const;
  static uint64_t advance_epoch();

  float disc_radius() const { return radius_; }  // the largest
  int tiles_x() const { return tiles_x_; }
  int tiles_y() const { return tiles_y_; }
  std::size_t tiles_built() const { return built_; }  // by the constructor (the changed tiles built before)
  std::size_t tiles_built_on_cast() const { return built_now_.load(std::memory_order_relaxed); }  // by casts since
  std::size_t tiles_ready() const;  // tiles with a scene, built here or shared

 private:
  struct Device;
  struct Tile;
  struct Slot;
  void lay_out(const ColumnGrid& grid, ArrayView<float> spacing, float factor, const SurfaceCaster* before,
               const std::vector<uint8_t>* rebuild);
  std::shared_ptr<Slot> extent(std::size_t t) const;  // null where the tile holds no point
  const Tile& scene_of(Slot& slot, std::size_t t) const;  // built on first use
  std::shared_ptr<const Tile> build(const Slot& slot, std::size_t t) const;
  std::shared_ptr<Device> device_;
  std::vector<std::shared_ptr<Slot>> slots_;  // tiles_y_ x tiles_x_, null where empty
  const ColumnGrid* grid_ = nullptr;
  ArrayView<float> spacing_;
  float factor_ = 1;
  ColumnLattice lattice_;
  int tiles_x_ = 0, tiles_y_ = 0;
  float radius_ = 0;
  std::size_t built_ = 0;
  mutable std::atomic<std::size_t> built_now_{0};
};

}  // namespace muons
