#pragma once
// What every bench prints with: wall time since a moment, and numbers for Markdown tables.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace muons::bench {

inline double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// v with `digits` decimals; "-" for a figure that does not exist (NaN, infinity).
inline std::string fmt(double v, int digits = 1) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace muons::bench
