#pragma once
// Dry runs: a plan driven by the simulated Husky on a heightmap rebuilt from the lidar map —
// the ground as the robot knows it, not the simulator's truth — before the real drive, as
// fleet software with a vehicle model would check a plan. A knife-edge spot (a trench before
// a rise, bumps in series on a climb) passes TA's patch-wise limits but stops or tips the
// vehicle model; the trial then asks for another plan (docs/SIMULATION.md, "Dry runs").
#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "drive.hpp"
#include "heightmap.hpp"
#include "husky.hpp"
#include "muons/terrain_map.hpp"

namespace muons::sim {

// How map_heightmap fills the cells without points (lidar shadows behind crests), ring by ring
// inward from their known rim: Mean, each from the mean of its known neighbours (a bridge at
// the rim's height); Lowest, from the lowest of them. A shadow is ground the beams passed
// above, so the truth lies below the rim: on T3's train maps the mean fill stands 6.7 cm
// above the truth on average (20 cm or more in a tenth of the shadow cells), the lowest 2 cm.
enum class HoleFill { Mean, Lowest };
// "mean" or "lowest"; InputError naming `field` otherwise.
HoleFill parse_hole_fill(const std::string& name, const std::string& field);

// The lidar map on `grid`'s cells (its extent and resolution; its heights are not read): each
// cell the mean height of the map points within half a cell, cells without points filled
// from their neighbours as `fill` says. The sim's terrains have one level, as DART's
// heightmap does.
Heightmap map_heightmap(const TerrainMap& map, const Heightmap& grid, HoleFill fill = HoleFill::Mean);

// `map` with its blur undone to first order: map + amount x (map - B map), B the [1 2 1] / 4
// blur along x then y (edges repeated). The lidar map is a blurred view of the ground (the
// voxel filter and the cell means act like one such pass: over 0.5 m its heights span 0.86 x
// the truth's on T3's train surfaces), so a dry run on it is kinder than the drive; amount 1
// is B's first-order inverse. A plane stays as it is (away from the edges).
Heightmap sharpened(const Heightmap& map, double amount);

// The grounds a plan's dry runs drive, in order: the map's heightmap (`mean_filled`, the
// world's, or rebuilt on its cells from `map` for another fill), then with sharpen > 0 that
// heightmap sharpened. Holds what it rebuilds, so it is neither copied nor moved.
class DryRunGrounds {
 public:
  DryRunGrounds(const Heightmap& mean_filled, const TerrainMap& map, HoleFill fill, double sharpen);
  DryRunGrounds(const DryRunGrounds&) = delete;
  DryRunGrounds& operator=(const DryRunGrounds&) = delete;
  const std::vector<const Heightmap*>& all() const { return grounds_; }
  const Heightmap& last() const { return *grounds_.back(); }  // the sharpened one, if any

 private:
  std::optional<Heightmap> filled_, sharp_;
  std::vector<const Heightmap*> grounds_;
};

// The vehicles a plan must drive in its dry runs: the study's Husky and a weaker twin with
// less tyre-ground friction (the least known of the model's figures), so that a spot the
// nominal Husky passes by luck is caught too.
std::vector<HuskyParams> dry_run_vehicles(const HuskyParams& nominal = {}, double weak_friction = 0.8);

// The drives of one ground's dry runs: each of `vehicles`, then the first of them from each
// of `start_offsets` to either side (what dry_run returns for a plan that passes them all).
int drives_per_ground(std::size_t vehicles, std::size_t start_offsets);

// How many of `vehicles` drive `path` to its goal on `ground`, in order, then the first of
// them again from starts moved each of `start_offsets` (m) to either side of the first
// segment, stopping at the first drive that fails (so a plan that passes all has
// dry_run(...) == drives_per_ground(vehicles.size(), start_offsets.size())). A drive is chaotic where a
// plan skims a knife edge: the same plan from a start 2 cm aside may stall or tip, and the
// offsets find such plans (docs/SIMULATION.md, "Dry runs"). With `min_progress` > 0 a drive
// passes only if it also covers that many metres in every options.progress_window s: where
// the vehicle model crawls on the map (a climb or a step at its limit), the real ground,
// rougher than the map, stops it.
// With `failed_at`, where the failing drive ended (the spot the vehicle model stalled or
// tipped at), when one failed.
int dry_run(const Heightmap& ground, const std::vector<Eigen::Vector2d>& path, const std::vector<HuskyParams>& vehicles,
            const DriveOptions& options, const std::vector<double>& start_offsets = {}, double min_progress = 0,
            Eigen::Vector2d* failed_at = nullptr);

// dry_run on each of `grounds` in turn (e.g. the map's heightmap, then it sharpened), the next
// only once every drive on the one before passed; returns the drives passed in all.
int dry_run(const std::vector<const Heightmap*>& grounds, const std::vector<Eigen::Vector2d>& path,
            const std::vector<HuskyParams>& vehicles, const DriveOptions& options,
            const std::vector<double>& start_offsets = {}, double min_progress = 0, Eigen::Vector2d* failed_at = nullptr);

// The same drives on every ground, none skipped after a failure: how many pass (`failed_at`:
// where the first failing one ended). Slower where a plan fails, but a finer score: when
// every plan of a trial fails somewhere, the first failure alone ranks most of them equal
// (on T3 most fail the first drive on the sharpened map), and the count of the rest is an
// estimate of how often the plan's drive goes wrong.
int dry_run_every_drive(const std::vector<const Heightmap*>& grounds, const std::vector<Eigen::Vector2d>& path,
                        const std::vector<HuskyParams>& vehicles, const DriveOptions& options,
                        const std::vector<double>& start_offsets = {}, double min_progress = 0,
                        Eigen::Vector2d* failed_at = nullptr);

// `path` with its first point moved `offset` m to the left of its first segment (negative:
// right).
std::vector<Eigen::Vector2d> offset_start(std::vector<Eigen::Vector2d> path, double offset);

// Places the Husky at the path's start facing the point the tracker steers to first (one
// look-ahead along the path), not along a possibly short first segment.
void place_at_start(Husky& husky, const std::vector<Eigen::Vector2d>& path, const PursuitParams& pursuit);

// A trial's drive: a Husky with `vehicle`'s figures placed at the path's start
// (place_at_start), then driving the path on `ground`. Trials, dry runs and replays
// (`muons-sim drive`) all drive this way, so a replay is the trial's drive.
DriveResult drive_plan(const Heightmap& ground, const HuskyParams& vehicle, const std::vector<Eigen::Vector2d>& path,
                       const DriveOptions& options, const DriveHook& hook = {});

}  // namespace muons::sim
