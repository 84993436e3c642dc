#pragma once
// TA over a grid of poses: the map as the planner judges it, cell by cell (the service's
// AssessRegion, muons-client assess-map, GeoTIFF rasters). Each cell centre's surface is cast
// once and the footprint assessed at every heading, exactly as TerrainAssessor::assess would
// at that pose; the "worst" form folds the headings into one layer.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "muons/terrain_assessor.hpp"

namespace muons {

// Requests larger than these are refused (a 2,048 x 2,048 grid; 16.7 M footprints, about a
// minute of one worker): split the region instead.
inline constexpr int64_t kMaxRegionCells = int64_t{1} << 22;
inline constexpr int64_t kMaxRegionEvaluations = int64_t{1} << 24;
inline constexpr int kMaxRegionHeadings = 64;

struct RegionSpec {
  double min_x = 0, min_y = 0, max_x = 0, max_y = 0;  // the box, in the map's frame (m)
  double resolution = 0.5;                             // cell size (m)
  std::vector<double> headings{0.0};                   // rad; one layer per heading...
  bool worst = false;                                  // ...or one layer, the worst over them
  std::optional<double> z_from;                        // cast down from here (a level), else from above
};

// The `worst_over` headings 0, 2 pi / n, ... (n in 1..kMaxRegionHeadings, else InputError).
std::vector<double> evenly_spaced_headings(int n, const std::string& field);

// Throws InputError naming the field ("min_x", "resolution", "headings", ...) on a bad spec.
void validate_region(const RegionSpec& spec);

// Rows run north to south, as rasters are stored: row 0 is the band just below max_y.
struct RegionGrid {
  double min_x = 0, max_y = 0, resolution = 0;
  int columns = 0, rows = 0;
  double centre_x(int column) const { return min_x + (column + 0.5) * resolution; }
  double centre_y(int row) const { return max_y - (row + 0.5) * resolution; }
};

// The grid covering a spec's box: whole cells from (min_x, max_y), the last ones reaching
// past max_x and below min_y when the box is not a multiple of the resolution.
RegionGrid region_grid(const RegionSpec& spec);

struct RegionCell {
  uint8_t verdict = 0;  // index into RegionAssessment::verdicts (0: traversable)
  float roll = 0, pitch = 0;  // rad, on the fitted plane (worst: the largest in magnitude)
  float roughness = 0;        // m, largest in the patch (worst: over the headings)
  int32_t points = 0;         // in the patch (worst: the fewest)
  float level = 0;            // surface height (m); NaN where no surface was found
};

// Verdict names as indices: "traversable" is 0, the rest in the order first met.
class VerdictTable {
 public:
  uint8_t index(TaReason reason);
  const std::vector<std::string>& names() const { return names_; }

 private:
  std::vector<std::string> names_{"traversable"};
};

struct RegionAssessment {
  RegionGrid grid;
  std::vector<double> headings;
  bool worst = false;
  std::vector<std::string> verdicts;            // names of RegionCell::verdict
  std::vector<std::vector<RegionCell>> layers;  // row-major cells, one layer per heading (or the worst)
  uint64_t evaluations = 0;
};

// Called after each row with its cells per layer; return false to stop (cancelled).
using RegionRowSink = std::function<bool(int row, const std::vector<std::vector<RegionCell>>& layers)>;

// Assesses the spec's grid row by row (validated first); returns false when the sink stopped
// it. `verdicts` grows as new reasons are met (the sink may read it at every row).
bool assess_region(const TerrainAssessor& ta, const RegionSpec& spec, VerdictTable& verdicts,
                   const RegionRowSink& sink);

// The whole raster in memory.
RegionAssessment assess_region(const TerrainAssessor& ta, const RegionSpec& spec);

}  // namespace muons
