#pragma once
// What the simulated Husky can really drive, measured on the same heightmap representation as
// the terrains (0.1 m cells): the largest step it climbs from rest and with a run-up, the
// largest bump it clears between its tracks, the steepest climb and descent, the steepest
// side slope it holds. Each figure is found by bisection over drives of the real model.
// From these comes the measured vehicle profile for the planner's terrain assessment.
#include <string>

#include "husky.hpp"
#include "muons/vehicle_model.hpp"

namespace muons::sim {

struct VehicleCapability {
  double step_from_rest = 0;   // m: a step across the path, front tyres touching it at the start
  double step_at_speed = 0;    // m: the same step after a 3 m run-up at full speed
  double belly_bump = 0;       // m: a 0.3 x 0.3 m block between the tracks, driven over
  double washboard = 0;        // m: bumps 0.3 m long across the path, one every 0.5, 0.8 or 1 m
  double climb_deg = 0;        // steepest ramp climbed to its top
  double rough_climb_deg = 0;  // the same ramp with washboard bumps 0.8 x the washboard figure
  double descent_deg = 0;      // steepest ramp driven down without tipping or losing control
  double side_slope_deg = 0;   // steepest side slope driven across, holding the line within 0.5 m
};

struct CapabilityOptions {
  double resolution = 0.1;  // heightmap cell (m), as the terrain presets
  double tolerance = 0.005; // bisection stops within this (m for steps, its tangent for angles)
  HuskyParams husky;
};

// Drives the model through each test (about a hundred short drives; a few seconds).
VehicleCapability measure_capability(const CapabilityOptions& options = {});

// measure_capability() with the default options, kept in cache_dir (a few numbers in a text
// file keyed by the model's parameters) so campaign workers measure once.
VehicleCapability cached_capability(const std::string& cache_dir);

// The planner's vehicle limits from the measured figures: the footprint and band stay the
// Husky's; roughness and ground clearance are the measured step and bump times `margin`
// (< 1: TA's plane fit smooths the ground, and the tracker drifts off the planned line);
// roll and pitch are the measured slopes times `margin`, but never looser than the paper's.
// With rough_climb, TA's rough-climb criterion too: the steepest climb falls linearly with
// roughness, from the smooth ramp's at 0 through the washboard ramp's at its bumps (x margin).
VehicleModel measured_vehicle(const VehicleCapability& c, double margin = 0.8, bool rough_climb = false);

// One line per figure, with the paper profile's limit beside it, for docs and benches.
std::string capability_table(const VehicleCapability& c, const VehicleModel& paper, const VehicleModel& measured);

}  // namespace muons::sim
