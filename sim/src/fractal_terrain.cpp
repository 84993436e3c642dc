#include "fractal_terrain.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <numeric>

#include "muons/error.hpp"
#include "muons/hash.hpp"
#include "muons/random.hpp"

namespace muons::sim {
namespace {

// Adds w(x, y) * layer to z, where w is `mask` (or 1). Each plane wave
// cos(k (x cos a + y sin a) + phi) is split as cos(kx') cos(ky'+phi) - sin(kx') sin(ky'+phi)
// so the trigonometry is per row and column, not per cell.
void add_layer(Heightmap& h, const WmLayer& l, Rng& rng, const std::vector<float>* mask) {
  const double A = l.L * std::pow(l.G / l.L, l.D - 2.0) * std::sqrt(std::log(l.gamma) / l.M);
  const double shortest = l.min_wavelength > 0 ? l.min_wavelength : 2.0 * h.resolution;
  const int n_max = std::max(0, static_cast<int>(std::floor(std::log(l.L / shortest) / std::log(l.gamma))));
  std::vector<double> cx(h.nx), sx(h.nx), cy(h.ny), sy(h.ny);
  std::vector<float> acc(h.z.size(), 0.0f);
  for (int m = 1; m <= l.M; ++m) {
    const double a = M_PI * m / l.M, ca = std::cos(a), sa = std::sin(a);
    for (int n = 0; n <= n_max; ++n) {
      const double amp = A * std::pow(l.gamma, (l.D - 3.0) * n);
      const double k = 2.0 * M_PI * std::pow(l.gamma, n) / l.L;
      const double phi = rng.uniform(0, 2 * M_PI);
      for (int i = 0; i < h.nx; ++i) {
        cx[i] = std::cos(k * ca * h.x(i));
        sx[i] = std::sin(k * ca * h.x(i));
      }
      for (int j = 0; j < h.ny; ++j) {
        cy[j] = std::cos(k * sa * h.y(j) + phi);
        sy[j] = std::sin(k * sa * h.y(j) + phi);
      }
      const float base = static_cast<float>(amp * std::cos(phi));
      for (int j = 0; j < h.ny; ++j) {
        float* row = acc.data() + static_cast<std::size_t>(j) * h.nx;
        const double c = cy[j], s = sy[j];
        for (int i = 0; i < h.nx; ++i) row[i] += base - static_cast<float>(amp * (cx[i] * c - sx[i] * s));
      }
    }
  }
  for (std::size_t k = 0; k < acc.size(); ++k) h.z[k] += mask ? (*mask)[k] * acc[k] : acc[k];
}

std::string upper(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::toupper(c); });
  return s;
}

}  // namespace

std::vector<std::string> terrain_preset_names() { return {"T1", "T2", "T3"}; }

std::string terrain_label(const std::string& name, uint64_t terrain_seed) {
  return terrain_seed == 0 ? name : name + "s" + std::to_string(terrain_seed);
}
std::string terrain_label(const TerrainSpec& t) { return terrain_label(t.name, t.realization); }

TerrainSpec terrain_preset(const std::string& name, uint64_t terrain_seed) {
  const std::string n = upper(name);
  TerrainSpec t;
  t.name = n;
  // A rolling base over the whole spectrum, and rougher patches where the mask is high.
  // G values and T3's mask: calibrated against the paper's straight-line success rates on
  // joined missions over 30 train seeds, for the study's trial, which backs out of stalls
  // (docs/campaigns/generalization/calibration; the first calibration, on one surface and
  // missions whose ends passed TA on the map, is in docs/SIMULATION.md).
  const auto layers = [](double D, double g_base, double g_patch) {
    WmLayer base;
    base.D = D;
    base.G = g_base;
    base.L = 100;
    base.min_wavelength = 0.6;  // no texture finer than the tyre
    WmLayer patch;
    patch.D = D;
    patch.G = g_patch;
    patch.L = 12.5;
    patch.masked = true;
    return std::vector<WmLayer>{base, patch};
  };
  if (n == "T1") {
    t.seed = 101;
    // Written as the calibrations' scales of the earlier G, so the surfaces are their rows' to the bit.
    t.layers = layers(2.45, 5.4e-3 * 0.94 * 1.1, 8.1e-3 * 0.94 * 1.1);
  } else if (n == "T2") {
    t.seed = 206;
    t.layers = layers(2.45, 5.4e-3 * 0.94 * 1.1, 8.1e-3 * 0.94 * 1.1);  // T1's: one class (generalization/calibration)
  } else if (n == "T3") {
    t.seed = 303;
    t.layers = layers(2.6, 2.34e-2, 4.563e-2);  // rough patches 1.3 x the first calibration's (generalization/calibration)
    // Patches 0.6 x as wide, with sharper edges: a line meets more of them, the ground between
    // stays smooth enough for 30 starts per surface (straight line 0.53 over 30 train surfaces).
    t.mask_sharpness = 6;
    t.mask_scale = 0.6;
  } else {
    throw InputError("terrain", "unknown terrain preset '" + name + "' (T1, T2 or T3)");
  }
  if (terrain_seed != 0) {
    t.realization = terrain_seed;
    t.seed = fnv1a64(t.name + "/" + std::to_string(t.seed) + "/" + std::to_string(terrain_seed));  // text: endian-free
  }
  return t;
}

void validate(const TerrainSpec& s) {
  if (!(s.size > 0) || s.size > 2000) throw InputError("size", "must be in (0, 2000] m");
  if (!(s.resolution >= 0.01) || s.size / s.resolution > 20000) throw InputError("resolution", "must be >= 0.01 m and give at most 20000 cells per side");
  if (!(s.mask_scale >= 0.05 && s.mask_scale <= 1)) throw InputError("mask_scale", "must be in [0.05, 1]");
  if (s.layers.empty()) throw InputError("layers", "a terrain needs at least one W-M layer");
  for (std::size_t i = 0; i < s.layers.size(); ++i) {
    const WmLayer& l = s.layers[i];
    const std::string f = "layers[" + std::to_string(i) + "].";
    if (!(l.D > 2 && l.D < 3)) throw InputError(f + "D", "must be in (2, 3)");
    if (!(l.G > 0)) throw InputError(f + "G", "must be > 0");
    if (!(l.L > 0)) throw InputError(f + "L", "must be > 0");
    if (!(l.gamma > 1)) throw InputError(f + "gamma", "must be > 1");
    if (l.M < 1 || l.M > 1000) throw InputError(f + "M", "must be in [1, 1000]");
  }
}

namespace {
Heightmap empty_grid(const TerrainSpec& s) {
  Heightmap h;
  h.resolution = s.resolution;
  h.nx = h.ny = static_cast<int>(std::round(s.size / s.resolution)) + 1;
  h.x0 = h.y0 = -s.size / 2;
  h.z.assign(static_cast<std::size_t>(h.nx) * h.ny, 0.0f);
  return h;
}
}  // namespace

Heightmap roughness_mask(const TerrainSpec& s) {
  validate(s);
  Heightmap m = empty_grid(s);
  WmLayer smooth;
  smooth.D = 2.2;
  smooth.L = s.size * s.mask_scale;  // at scale 1 the earlier surfaces' bits
  smooth.G = 1e-3;
  smooth.min_wavelength = s.size / 4 * s.mask_scale;
  Rng mask_rng(s.seed ^ 0x9e3779b97f4a7c15ull);
  add_layer(m, smooth, mask_rng, nullptr);
  double mean = 0, var = 0;
  for (float v : m.z) mean += v;
  mean /= m.z.size();
  for (float v : m.z) var += (v - mean) * (v - mean);
  const double sd = std::sqrt(var / m.z.size()) + 1e-12;
  for (float& v : m.z)
    // At offset 0 this is the expression every earlier surface was made with, to the bit.
    v = static_cast<float>(1.0 / (1.0 + std::exp(-s.mask_sharpness * (v - mean + s.mask_offset * sd) / sd)));
  return m;
}

Heightmap generate_terrain(const TerrainSpec& s) {
  validate(s);
  Heightmap h = empty_grid(s);
  Rng rng(s.seed);
  std::vector<float> mask;
  if (std::any_of(s.layers.begin(), s.layers.end(), [](const WmLayer& l) { return l.masked; }))
    mask = roughness_mask(s).z;
  for (const WmLayer& l : s.layers) add_layer(h, l, rng, l.masked ? &mask : nullptr);
  return h;
}

double estimate_fractal_dimension(const Heightmap& h, double min_lag, double max_lag) {
  std::vector<double> lx, ly;
  for (int lag = std::max(1, static_cast<int>(std::round(min_lag / h.resolution)));
       lag * h.resolution <= max_lag + 1e-9 && lag < std::min(h.nx, h.ny) / 2; lag = std::max(lag + 1, lag * 3 / 2)) {
    double sum = 0;
    std::size_t n = 0;
    for (int j = 0; j < h.ny; j += 2)
      for (int i = 0; i + lag < h.nx; i += 2) {
        const double d1 = h.at(i + lag, j) - h.at(i, j);
        sum += d1 * d1;
        ++n;
      }
    for (int j = 0; j + lag < h.ny; j += 2)
      for (int i = 0; i < h.nx; i += 2) {
        const double d2 = h.at(i, j + lag) - h.at(i, j);
        sum += d2 * d2;
        ++n;
      }
    lx.push_back(std::log(lag * h.resolution));
    ly.push_back(std::log(0.5 * sum / n));
  }
  if (lx.size() < 2) throw InputError("lags", "need at least two lags between min_lag and max_lag");
  const double mx = std::accumulate(lx.begin(), lx.end(), 0.0) / lx.size();
  const double my = std::accumulate(ly.begin(), ly.end(), 0.0) / ly.size();
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < lx.size(); ++k) {
    sxy += (lx[k] - mx) * (ly[k] - my);
    sxx += (lx[k] - mx) * (lx[k] - mx);
  }
  const double H = 0.5 * sxy / sxx;
  return 3.0 - H;
}

std::vector<TerrainClass> classify(const Heightmap& h, const ClassThresholds& t) {
  std::vector<TerrainClass> out(h.z.size(), TerrainClass::Low);
  const int r = std::max(1, static_cast<int>(std::round(t.baseline / (2 * h.resolution))));
  for (int j = 0; j < h.ny; ++j)
    for (int i = 0; i < h.nx; ++i) {
      const int i0 = std::max(0, i - r), i1 = std::min(h.nx - 1, i + r);
      const int j0 = std::max(0, j - r), j1 = std::min(h.ny - 1, j + r);
      const double gx = (h.at(i1, j) - h.at(i0, j)) / ((i1 - i0) * h.resolution);
      const double gy = (h.at(i, j1) - h.at(i, j0)) / ((j1 - j0) * h.resolution);
      const double g = std::hypot(gx, gy);
      out[static_cast<std::size_t>(j) * h.nx + i] = g < t.low_max ? TerrainClass::Low : g < t.semi_max ? TerrainClass::Semi : TerrainClass::High;
    }
  return out;
}

}  // namespace muons::sim
