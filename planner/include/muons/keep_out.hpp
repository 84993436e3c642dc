#pragma once
// Keep-out zones: ground a plan must not drive, whatever TA says of it (an operator's no-go
// area, a spot where fleet software's vehicle model stalled). A pose whose footprint reaches
// into a zone fails TA with reason "keep_out", and no start forgiveness lets it pass.
#include <string>
#include <vector>

namespace muons {

struct KeepOutZone {
  double x = 0, y = 0;  // centre (m)
  double radius = 0;    // m, > 0
};

// Throws InputError naming `field`[i] unless every zone is finite with a radius in
// (0, kMaxKeepOutRadius], and none holds the point (sx, sy) or (gx, gy) (the start and goal:
// a plan could neither leave nor reach it).
constexpr double kMaxKeepOutRadius = 10000;  // m
void validate_keep_out(const std::vector<KeepOutZone>& zones, double sx, double sy, double gx, double gy,
                       const std::string& field = "keep_out");

// Whether the rectangle length x width centred at (x, y), heading yaw, reaches into a zone.
bool footprint_in_zone(const KeepOutZone& zone, double x, double y, double yaw, double length, double width);
// The same with the heading as its cosine and sine (TA tests every zone at one pose).
bool footprint_in_zone(const KeepOutZone& zone, double x, double y, double cos_yaw, double sin_yaw, double length,
                       double width);

}  // namespace muons
