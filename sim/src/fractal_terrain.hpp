#pragma once
// Multifractal terrains from Weierstrass-Mandelbrot (W-M) surfaces, after the generator the
// paper cites:
//   z(x, y) = A sum_{m=1..M} sum_{n=0..n_max} gamma^{(D-3) n}
//             [cos phi_mn - cos(2 pi gamma^n r / L cos(theta - pi m / M) + phi_mn)],
//   A = L (G / L)^{D-2} (ln gamma / M)^{1/2},
// with D the fractal dimension, G the roughness scale, L the sample length, gamma the
// frequency density, M the number of ridges and phi_mn seeded uniform phases. A terrain is
// a sum of W-M layers, each optionally masked by a smooth field so that roughness varies
// across the map (that variation is what makes it multifractal).
#include <cstdint>
#include <string>
#include <vector>

#include "heightmap.hpp"

namespace muons::sim {

struct WmLayer {
  double D = 2.45;       // fractal dimension, in (2, 3)
  double G = 1e-3;       // roughness scale (m): the amplitude constant
  double L = 100;        // sample length (m): the longest wavelength
  double gamma = 1.5;    // frequency density, > 1
  int M = 10;            // ridges (directions)
  double min_wavelength = 0;  // shortest wavelength (m); 0: two grid cells
  bool masked = false;   // weight this layer by the terrain's roughness mask
};

struct TerrainSpec {
  std::string name;
  uint64_t realization = 0;  // the terrain seed a preset was realized with (0: its own surface)
  double size = 100;        // square side (m), centred on the origin
  double resolution = 0.1;  // m per cell
  uint64_t seed = 1;
  std::vector<WmLayer> layers;
  // The mask: a smooth W-M field (D 2.2, wavelength >= size/4) squashed to [0, 1] with this
  // steepness; masked layers are weighted by it.
  double mask_sharpness = 3.0;
  // Where the mask is 0.5, in the smooth field's standard deviations below its mean: 0 gives
  // rough patches half the map, 0.25 about 60 %, -0.25 about 40 %.
  double mask_offset = 0.0;
  // The mask's wavelengths as a share of the defaults (longest = size, shortest = size/4):
  // 0.5 gives patches half as wide, so a line meets about twice as many at the same share.
  double mask_scale = 1.0;
};

// The paper's terrains: T1 and T2 share D = 2.45 with different seeds, T3 has D = 2.6.
// Names are case-insensitive; throws InputError for an unknown name. `terrain_seed` picks a
// realization of the class: 0 is the preset's own surface, k > 0 another surface with the
// same layers (its phases and mask drawn from a seed derived from the preset's and k).
TerrainSpec terrain_preset(const std::string& name, uint64_t terrain_seed = 0);
// "T1" for a preset's own surface, "T1s4" for its realization 4: names maps, keys and rows.
std::string terrain_label(const std::string& name, uint64_t terrain_seed);
std::string terrain_label(const TerrainSpec& spec);
std::vector<std::string> terrain_preset_names();

// Throws InputError naming the field on bad values.
void validate(const TerrainSpec& spec);
Heightmap generate_terrain(const TerrainSpec& spec);
// The weight in [0, 1] of the masked (rough-patch) layers per DEM cell.
Heightmap roughness_mask(const TerrainSpec& spec);

// Fractal dimension estimated from the surface's variogram (structure function) over lags
// between min_lag and max_lag: gamma(h) ~ h^{2H}, D = 3 - H.
double estimate_fractal_dimension(const Heightmap& h, double min_lag, double max_lag);

// Terrain classes per DEM cell from the local elevation gradient, by central differences
// over `baseline` (about the vehicle's wheelbase, so sub-wheel texture does not dominate):
// low below low_max, semi below semi_max, high above.
enum class TerrainClass : uint8_t { Low, Semi, High };
struct ClassThresholds {
  double low_max = 0.20;   // |grad z|: 11.3 deg
  double semi_max = 0.45;  // 24.2 deg
  double baseline = 1.0;   // m
};
std::vector<TerrainClass> classify(const Heightmap& h, const ClassThresholds& t = {});

}  // namespace muons::sim
