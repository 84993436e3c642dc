#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "cache_file.hpp"
#include "capability.hpp"
#include "dry_run.hpp"
#include "ground_truth_routes.hpp"
#include "muons/error.hpp"
#include "muons/hash.hpp"
#include "muons/point_cloud_io.hpp"

namespace muons::sim {
namespace {

// Everything the terrain depends on, as text.
std::string describe_terrain(const TerrainSpec& t) {
  std::ostringstream o;
  o.precision(17);
  o << t.size << " " << t.resolution << " " << t.seed << " " << t.mask_sharpness;
  if (t.mask_offset != 0) o << " offset " << t.mask_offset;  // absent at 0: earlier maps keep their keys
  if (t.mask_scale != 1) o << " mask scale " << t.mask_scale;  // likewise at 1
  for (const WmLayer& l : t.layers)
    o << " [" << l.D << " " << l.G << " " << l.L << " " << l.gamma << " " << l.M << " " << l.min_wavelength << " " << l.masked << "]";
  return o.str();
}

// Everything the map depends on, as text. v2: the exact ray walk and the ordered voxel filter.
std::string describe(const WorldSpec& w) {
  std::ostringstream o;
  o.precision(17);
  const LidarModel& L = w.lidar.lidar;
  o << "v2 " << describe_terrain(w.terrain) << " lidar " << L.beams << " " << L.vertical_fov_deg << " " << L.columns << " "
    << L.max_range << " " << L.min_range << " " << L.mount_height << " " << w.lidar.sweep.line_spacing << " "
    << w.lidar.sweep.scan_spacing << " " << w.lidar.sweep.margin << " " << w.lidar.voxel;
  return o.str();
}

std::string hex(uint64_t v) {
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

// The lidar map (scanned, or read from the cache and checked), and the missions (drawn, or
// read from the cache).
void make_map(World& w, const std::string& cache_dir, void (*progress)(const std::string&));
void draw_world_missions(World& w, const std::string& cache_dir, void (*progress)(const std::string&));

}  // namespace

std::string map_checksum(const PointList& points) {
  uint64_t h = fnv1a64("", 0);
  for (const Point& p : points) {
    // Each float's bits in little-endian order, so the checksum names the values, not the host.
    for (int a = 0; a < 3; ++a) {
      uint32_t bits;
      const float v = p[a];
      std::memcpy(&bits, &v, sizeof bits);
      const unsigned char b[4] = {static_cast<unsigned char>(bits), static_cast<unsigned char>(bits >> 8),
                                  static_cast<unsigned char>(bits >> 16), static_cast<unsigned char>(bits >> 24)};
      h = fnv1a64(b, 4, h);
    }
  }
  return hex(h);
}

WorldSpec world_preset(const std::string& terrain, double size, double distance, uint64_t terrain_seed) {
  WorldSpec w;
  w.terrain = terrain_preset(terrain, terrain_seed);
  if (size > 0) w.terrain.size = size;
  w.missions.min_separation = std::min(w.missions.min_separation, w.terrain.size / 10);  // 10 m on 100 m
  w.missions.seed = w.terrain.seed;
  if (distance > 0) w.missions.distance = distance;
  return w;
}

World make_world(const WorldSpec& spec, const std::string& cache_dir, void (*progress)(const std::string&),
                 WorldParts parts) {
  World w;
  w.spec = spec;
  w.label = terrain_label(spec.terrain);
  w.terrain = generate_terrain(spec.terrain);
  w.map_key = (spec.terrain.name.empty() ? std::string("terrain") : w.label) + "-" + hex(fnv1a64(describe(spec)));
  std::filesystem::create_directories(cache_dir);
  if (parts.missions) validate_mission_options(w.terrain, spec.missions);  // before minutes of scanning
  if (parts.map) make_map(w, cache_dir, progress);
  if (parts.missions) draw_world_missions(w, cache_dir, progress);
  return w;
}

namespace {

void make_map(World& w, const std::string& cache_dir, void (*progress)(const std::string&)) {
  const WorldSpec& spec = w.spec;
  w.map_path = cache_dir + "/" + w.map_key + ".pcd";
  const std::string sum_path = w.map_path + ".checksum";
  PointList points;
  if (std::filesystem::exists(w.map_path)) {
    std::string stored;
    try {
      points = load_point_cloud(w.map_path).points;
      w.map_checksum = map_checksum(points);
      std::ifstream in(sum_path);
      in >> stored;
    } catch (const InputError&) {  // unreadable: as damaged
    }
    if (stored.empty() || stored != w.map_checksum) {  // a damaged cache entry: scan again
      if (progress) progress("cached map " + w.map_path + " does not match its checksum; scanning it again");
      points.clear();
    }
  }
  if (points.empty()) {
    if (progress) progress("scanning " + w.map_key + " with the virtual lidar...");
    LidarMapStats st;
    points = scan_terrain(w.terrain, spec.lidar, &st);
    w.map_checksum = map_checksum(points);
    save_point_cloud(w.map_path, points);  // written to a temporary file and renamed
    write_cache_file(sum_path, w.map_checksum + "\n");
    if (progress) {
      char line[240];
      std::snprintf(line, sizeof line, "map %s: %zu scans, %zu rays, %zu hits, %zu points after the voxel filter, %.1f s",
                    w.map_key.c_str(), st.scans, st.rays, st.hits, st.points, st.ms / 1000);
      progress(line);
    }
  }
  if (progress) progress("map " + w.map_key + " checksum " + w.map_checksum);
  w.map = TerrainMap::build(std::move(points));
  w.map_ground = std::make_shared<const Heightmap>(map_heightmap(*w.map, w.terrain));
}

void draw_world_missions(World& w, const std::string& cache_dir, void (*progress)(const std::string&)) {
  const WorldSpec& spec = w.spec;
  // Missions depend on the terrain (the ground truth), the options and the vehicle that must
  // be able to drive them — the measured capability itself (margin 1), not the planner's
  // stricter profile: a mission the Husky can drive and the planner cannot is the planner's
  // failure — and not on the map or the planner. Kept in the cache: the ground-truth
  // search takes a few seconds per terrain.
  const VehicleModel vehicle = measured_vehicle(cached_capability(cache_dir), 1.0);
  const GroundTruthOptions truth;
  std::ostringstream mkey;
  mkey.precision(17);
  const MissionOptions& mo = spec.missions;
  mkey << "missions v6 " << describe_terrain(spec.terrain) << " " << mo.count << " " << mo.distance << " " << mo.margin << " "
       << mo.clear_radius << " " << mo.min_separation << " " << mo.seed << " " << mo.classes.low_max << " "
       << mo.classes.semi_max << " " << mo.classes.baseline << " truth " << truth.lattice << " " << truth.roughness_radius
       << " " << truth.turn_cost << " vehicle " << vehicle.length << " " << vehicle.width << " " << vehicle.roughness_limit
       << " " << vehicle.ground_clearance << " " << vehicle.roll_limit << " " << vehicle.pitch_min << " " << vehicle.pitch_max;
  const std::string missions_path = cache_dir + "/" + w.label + "-missions-" + hex(fnv1a64(mkey.str())) + ".txt";
  if (std::ifstream in(missions_path); in) {
    MissionDraw& d = w.draw;
    std::string tag;
    if (in >> tag >> d.candidates >> d.off_map >> d.class_refused >> d.too_close >> d.refused && tag == "draw") {
      Mission m;
      while (in >> m.index >> m.sx >> m.sy >> m.gx >> m.gy >> m.reference_length) d.missions.push_back(m);
    }
    if (static_cast<int>(d.missions.size()) == mo.count) {
      w.missions = std::move(d.missions);
      return;
    }
    w.draw = {};  // torn or stale: draw again
  }
  if (progress) progress("drawing " + std::to_string(mo.count) + " missions on " + w.label + ", joined on the ground truth...");
  const GroundTruthRoutes routes(w.terrain, vehicle, truth);
  w.draw = random_missions(w.terrain, mo, [&](Mission& m) {
    const auto length = routes.shortest_length(m.sx, m.sy, m.gx, m.gy);
    if (!length) return false;
    m.reference_length = *length;
    return true;
  });
  w.missions = std::move(w.draw.missions);
  if (progress) {
    char line[300];
    std::snprintf(line, sizeof line,
                  "%s: %zu missions from %ld candidates; refused %ld with the goal off the map, %ld on the wrong class, "
                  "%ld within %.0f m of another start or goal, %ld not joined on the ground truth",
                  w.label.c_str(), w.missions.size(), w.draw.candidates, w.draw.off_map, w.draw.class_refused,
                  w.draw.too_close, mo.min_separation, w.draw.refused);
    progress(line);
  }
  std::ostringstream out;
  out.precision(17);
  const MissionDraw& d = w.draw;
  out << "draw " << d.candidates << " " << d.off_map << " " << d.class_refused << " " << d.too_close << " " << d.refused << "\n";
  for (const Mission& m : w.missions)
    out << m.index << " " << m.sx << " " << m.sy << " " << m.gx << " " << m.gy << " " << m.reference_length << "\n";
  write_cache_file(missions_path, out.str());
}

}  // namespace

}  // namespace muons::sim
