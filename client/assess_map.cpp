// muons-client assess-map: a map (or a box of it) as TA judges it, from AssessRegion, printed
// as counts per verdict and drawn as a PNG with legend, scale bar and north arrow, or written
// as a GeoTIFF for GIS tools.
#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>

#include "client.hpp"
#include "muons/error.hpp"
#include "muons/geo_export.hpp"
#include "muons/region_picture.hpp"

namespace muons::client {
namespace {

// The waypoints of a plan written by `muons-client plan --out FILE` (a PlanResponse as JSON).
std::vector<Eigen::Vector2d> plan_path(const std::string& file) {
  v1::PlanResponse plan;
  google::protobuf::util::JsonParseOptions o;
  o.ignore_unknown_fields = true;
  const auto st = google::protobuf::util::JsonStringToMessage(cli::read_file(file, "--plan"), &plan, o);
  if (!st.ok()) throw InputError("--plan", file + ": not a plan written by muons-client plan --out (" + std::string(st.message()) + ")");
  if (plan.waypoints().empty()) throw InputError("--plan", file + ": the plan has no path (outcome " + v1::PlanOutcome_Name(plan.outcome()) + ")");
  std::vector<Eigen::Vector2d> path;
  for (const auto& w : plan.waypoints()) path.emplace_back(w.x(), w.y());
  return path;
}

}  // namespace

int cmd_assess_map(Client& c, const cli::Args& a, const std::string& map) {
  v1::AssessRegionRequest req;
  req.set_map(map);
  choose_vehicle(a, req);
  if (auto b = a.get("box")) {
    const auto v = cli::parse_list("--box", *b, 4, 4);
    req.set_min_x(v[0]), req.set_min_y(v[1]), req.set_max_x(v[2]), req.set_max_y(v[3]);
  }
  if (auto r = a.get("res")) req.set_resolution(cli::parse_positive("--res", *r, "m"));
  for (const std::string& h : a.all("heading")) req.add_headings(cli::parse_double("--heading", h) * M_PI / 180.0);
  if (auto n = a.get("headings")) {
    if (req.headings_size() > 0) throw InputError("--headings", "give --headings N (worst over N) or --heading DEG, not both");
    req.set_worst_over_headings(static_cast<uint32_t>(cli::parse_int("--headings", *n, 1, kMaxRegionHeadings)));
  }
  if (auto z = a.get("z-from")) req.set_z_from(cli::parse_double("--z-from", *z));
  const int layer = a.get("layer") ? static_cast<int>(cli::parse_int("--layer", *a.get("layer"), 0, kMaxRegionHeadings - 1)) : 0;
  const std::vector<Eigen::Vector2d> path = a.get("plan") ? plan_path(*a.get("plan")) : std::vector<Eigen::Vector2d>{};

  grpc::ClientContext ctx;
  c.prepare(ctx);
  auto reader = c.stub->AssessRegion(&ctx, req);
  v1::AssessRegionResponse m;
  v1::RegionGrid grid;
  v1::RegionSummary summary;
  RegionAssessment region;
  while (reader->Read(&m)) {
    if (m.has_grid()) {
      grid = m.grid();
      region.grid = {grid.min_x(), grid.max_y(), grid.resolution(), static_cast<int>(grid.columns()), static_cast<int>(grid.rows())};
      region.headings.assign(grid.headings().begin(), grid.headings().end());
      region.worst = grid.worst();
      region.layers.resize(grid.layers());
      for (auto& l : region.layers) l.reserve(std::size_t{grid.columns()} * grid.rows());
      std::fprintf(stderr, "assessing %u x %u cells of %.2f m (%s) for %s...\n", grid.columns(), grid.rows(),
                   grid.resolution(), grid.worst() ? ("worst over " + std::to_string(grid.headings_size()) + " headings").c_str()
                                                   : (std::to_string(grid.layers()) + " headings").c_str(),
                   grid.vehicle_profile().c_str());
    } else if (m.has_rows()) {
      const auto& rows = m.rows();
      if (rows.layer() >= region.layers.size()) throw std::runtime_error("the server sent a layer the grid does not have");
      for (const auto& cell : rows.cells()) {
        RegionCell rc;
        rc.verdict = static_cast<uint8_t>(cell.verdict());
        rc.roll = cell.roll(), rc.pitch = cell.pitch(), rc.roughness = cell.roughness();
        rc.points = static_cast<int32_t>(cell.points());
        rc.level = cell.has_level() ? cell.level() : std::numeric_limits<float>::quiet_NaN();
        region.layers[rows.layer()].push_back(rc);
      }
      region.verdicts.assign(rows.verdicts().begin(), rows.verdicts().end());
    } else if (m.has_summary()) {
      summary = m.summary();
    }
  }
  const grpc::Status st = reader->Finish();
  if (!st.ok()) return rpc_failed(st);
  for (const auto& l : region.layers)
    if (l.size() != std::size_t{grid.columns()} * grid.rows()) throw std::runtime_error("the server's answer is incomplete");

  if (c.json) {
    v1::AssessRegionResponse g, s;
    *g.mutable_grid() = grid;
    *s.mutable_summary() = summary;
    std::cout << to_json(g) << to_json(s);
  } else {
    int64_t total = 0;
    for (const auto& rc : summary.cells()) total += rc.count();
    std::printf("grid        %u x %u cells of %.2f m from (%.2f, %.2f) west-north, %u layer%s, vehicle %s\n", grid.columns(),
                grid.rows(), grid.resolution(), grid.min_x(), grid.max_y(), grid.layers(), grid.layers() == 1 ? "" : "s",
                grid.vehicle_profile().c_str());
    for (const auto& rc : summary.cells())
      std::printf("  %-12s %9lld cells  %5.1f %%\n", rc.reason().c_str(), static_cast<long long>(rc.count()),
                  total ? 100.0 * rc.count() / total : 0.0);
    std::printf("server      %llu TA evaluations in %.0f ms (queued %.0f ms)\n",
                static_cast<unsigned long long>(summary.ta_evaluations()), summary.time_ms(), summary.queued_ms());
  }
  if (auto png = a.get("png")) {
    RegionPictureOptions o;
    o.layer = layer;
    o.path = path;
    char line[96];
    o.title.push_back("map " + map);
    std::snprintf(line, sizeof line, "TA: %s", grid.vehicle_profile().c_str());
    o.title.push_back(line);
    if (region.worst) std::snprintf(line, sizeof line, "worst of %d headings", grid.headings_size());
    else std::snprintf(line, sizeof line, "heading %.0f deg", region.headings.at(std::min<std::size_t>(layer, region.headings.size() - 1)) * 180 / M_PI);
    o.title.push_back(line);
    std::snprintf(line, sizeof line, "%.2f m cells", grid.resolution());
    o.title.push_back(line);
    write_region_png(*png, region, o);
    std::fprintf(stderr, "wrote %s\n", png->c_str());
  }
  if (auto tif = a.get("geotiff")) {
    write_region_geotiff(*tif, region, grid.crs(), grid.xy_unit_m() > 0 ? grid.xy_unit_m() : 1.0);
    std::fprintf(stderr, "wrote %s%s\n", tif->c_str(), grid.crs().empty() ? " (the map declares no CRS)" : "");
  }
  return 0;
}

}  // namespace muons::client
