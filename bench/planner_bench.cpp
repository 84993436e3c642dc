// muons-bench-planner: measures map ingest, TA throughput, the spatial-index peers and
// plan time per phase with success rate on a generated rough terrain over random 35 m
// missions, for the paper's PS3, PS13, PS18 and DoPC, with edge checks on and off.
// Prints a Markdown report (docs/BENCHMARKS.md is made from it).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>
#include <unistd.h>

#include "report.hpp"
#include "cli_args.hpp"
#include "muons/vehicle_profile.hpp"
#include "index_peers.hpp"
#include "missions.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/random.hpp"
#include "muons/synthetic_terrain.hpp"

namespace {

using namespace muons;
using Clock = std::chrono::steady_clock;
using bench::fmt;
using bench::ms_since;

using bench::cpu_model;
using bench::percentile;

struct Run {
  PlanOutcome outcome;
  double total_ms;
  double phase_ms[3] = {NAN, NAN, NAN};
  double excess = NAN;
  uint64_t ta = 0;
  bool edges_valid = true;
};


}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv,
                   {"size", "spacing", "seed", "missions", "distance", "presets", "index-queries", "ta-queries", "out",
                    "profiles"},
                   {"no-paper-mode"});
    const double size = args.get("size") ? cli::parse_double("--size", *args.get("size")) : 100.0;
    const double spacing = args.get("spacing") ? cli::parse_double("--spacing", *args.get("spacing")) : 0.1;
    const uint64_t seed = args.get("seed") ? cli::parse_seed("--seed", *args.get("seed")) : 1;
    const int missions_n = args.get("missions") ? cli::parse_int("--missions", *args.get("missions")) : 100;
    const double distance = args.get("distance") ? cli::parse_positive("--distance", *args.get("distance"), "m") : 35.0;
    const std::size_t index_q = args.get("index-queries") ? cli::parse_int("--index-queries", *args.get("index-queries"), 1, 100000000) : 100000;
    const std::size_t ta_q = args.get("ta-queries") ? cli::parse_int("--ta-queries", *args.get("ta-queries"), 1, 100000000) : 200000;
    std::vector<std::string> presets;
    {
      std::stringstream ss(args.get("presets").value_or("PS3,PS13,PS18,DoPC"));
      for (std::string p; std::getline(ss, p, ',');) {
        if (!find_parameter_set(p)) throw InputError("--presets", "unknown parameter set '" + p + "'");
        presets.push_back(p);
      }
    }
    std::ostringstream md;
    md << "Machine: " << cpu_model() << ", " << std::thread::hardware_concurrency() << " hardware threads.\n"
       << "Terrain: procedural rough terrain, " << size << " x " << size << " m at " << spacing << " m, seed " << seed
       << ".\n\n";

    // Ingest: generate, write a binary PCD, read it back and build the map.
    std::fprintf(stderr, "bench: generating the terrain...\n");
    synthetic::RoughTerrainOptions opt;
    opt.size = size;
    opt.spacing = spacing;
    opt.seed = seed;
    const PointList generated = synthetic::rough_terrain(opt);
    const std::string pcd = (std::filesystem::temp_directory_path() / ("muons-bench-" + std::to_string(getpid()) + ".pcd")).string();
    save_point_cloud(pcd, generated);
    auto t0 = Clock::now();
    LoadedCloud cloud = load_point_cloud(pcd);
    const double load_ms = ms_since(t0);
    std::filesystem::remove(pcd);
    auto map = TerrainMap::build(std::move(cloud.points), {}, cloud.origin);
    const MapStats& st = map->stats();
    // Every Embree scene, as casts everywhere would build them (ingest builds none).
    const auto t_scenes = Clock::now();
    map->caster().build_all();
    const double scenes_ms = ms_since(t_scenes);
    md << "## Ingest\n\n| points | PCD load | index | normals + roughness | Embree BVH | total ingest |\n"
       << "|---:|---:|---:|---:|---:|---:|\n| " << st.points << " | " << fmt(load_ms, 0) << " ms | " << fmt(st.index_ms, 0)
       << " ms | " << fmt(st.normals_ms, 0) << " ms | " << fmt(st.embree_ms + scenes_ms, 0) << " ms | **"
       << fmt(load_ms + st.total_ms + scenes_ms, 0) << " ms** |\n\n";
    std::fprintf(stderr, "bench: ingest %.0f ms\n", load_ms + st.total_ms + scenes_ms);

    // Spatial index peers, same points and queries.
    std::fprintf(stderr, "bench: spatial index peers...\n");
    PointList map_points;
    map_points.reserve(map->grid().size());
    map->for_each_point([&](uint32_t k) { map_points.push_back(map->points()[k]); });
    const auto idx = bench::compare_indexes(map_points, st.roughness_radius, index_q, seed + 7);
    md << "## Radius queries (r = " << st.roughness_radius << " m, " << index_q << " queries, one thread)\n\n"
       << "| index | build | per query | mean neighbours | query time vs column grid |\n|---|---:|---:|---:|---:|\n";
    for (const auto& t : idx)
      md << "| " << t.name << " | " << fmt(t.build_ms, 0) << " ms | " << fmt(t.query_us, 2) << " us | "
         << fmt(t.mean_neighbours, 1) << " | " << fmt(t.query_us / idx[0].query_us, 2) << "x |\n";
    md << "\n";

    // TA throughput: random poses, one thread.
    const TerrainAssessor ta(map, VehicleModel{});
    {
      Rng rng(seed + 11);
      const Bounds& b = map->bounds();
      std::vector<std::array<double, 3>> poses(ta_q);
      for (auto& p : poses) p = {rng.uniform(b.min.x(), b.max.x()), rng.uniform(b.min.y(), b.max.y()), rng.uniform(-M_PI, M_PI)};
      std::map<TaReason, int> reasons;
      t0 = Clock::now();
      for (const auto& p : poses) reasons[ta.assess(p[0], p[1], p[2]).reason]++;
      const double ta_ms = ms_since(t0);
      t0 = Clock::now();
      std::size_t hits = 0;
      for (const auto& p : poses) hits += map->surface_z(p[0], p[1]).has_value();
      const double ray_ms = ms_since(t0);
      md << "## Terrain assessment (one thread, " << ta_q << " random poses)\n\n"
         << "| TA queries/s (ray cast + patch fit) | ray casts/s alone | traversable | hole/off map | obstacle | roll | pitch | rough |\n"
         << "|---:|---:|---:|---:|---:|---:|---:|---:|\n| **" << fmt(ta_q / ta_ms * 1000, 0) << "** | "
         << fmt(ta_q / ray_ms * 1000, 0) << " | ";
      for (TaReason r : {TaReason::Traversable, TaReason::Hole, TaReason::Obstacle, TaReason::Roll, TaReason::Pitch, TaReason::Rough}) {
        int n = reasons[r] + (r == TaReason::Hole ? reasons[TaReason::OffMap] : 0);
        md << fmt(100.0 * n / ta_q, 1) << " % | ";
      }
      md << "\n\n";
      (void)hits;
    }

    // Missions and plans.
    const auto missions = bench::random_missions(ta, missions_n, distance, seed + 13);
    std::fprintf(stderr, "bench: %zu missions of %.0f m\n", missions.size(), distance);
    int straight_ok = 0;  // how hard the missions are: does the straight segment pass the edge check?
    for (const bench::Mission& m : missions) {
      const auto z = map->surface_z(m.sx, m.sy);
      straight_ok += z && ta.check_edge(Pose{m.sx, m.sy, *z, 0, 0, 0}, m.gx, m.gy, 0.25).ok;
    }
    md << "Missions: " << missions.size() << " random " << distance << " m start/goal pairs that pass TA; the straight "
       << "segment between them passes the edge check in " << straight_ok << " of them.\n\n";
    const bool paper = !args.flag("no-paper-mode");
    std::map<std::string, std::vector<Run>> runs[2];  // [0] edges checked, [1] paper mode
    for (int mode = 0; mode < (paper ? 2 : 1); ++mode)
      for (const auto& name : presets) {
        auto& rs = runs[mode][name];
        for (std::size_t i = 0; i < missions.size(); ++i) {
          PlanRequest req;
          req.start = {missions[i].sx, missions[i].sy};
          req.goal = {missions[i].gx, missions[i].gy};
          req.params = *find_parameter_set(name);
          req.options.check_edges = mode == 0;
          req.seed = 1000 + i;
          const PlanResult res = plan(map, req);
          Run r{res.outcome, res.time_ms};
          for (std::size_t p = 0; p < res.phases.size() && p < 3; ++p) r.phase_ms[p] = res.phases[p].time_ms;
          r.ta = res.ta_evaluations;
          if (res.outcome == PlanOutcome::Success) {
            r.excess = res.path_length - distance;
            r.edges_valid = first_invalid_segment(ta, res.waypoints, req.options.edge_spacing) < 0;
          }
          rs.push_back(r);
          if ((i + 1) % 25 == 0 || i + 1 == missions.size())
            std::fprintf(stderr, "bench: %s %s %zu/%zu\n", name.c_str(), mode ? "paper-mode" : "edges", i + 1,
                         missions.size());
        }
      }
    const auto table = [&](int mode) {
      md << "| PS | SR | median PT | p95 PT | Bi-RRT med / p95 | RRT* med / p95 | LTO med / p95 | median excess (planned) | median TA evals | paths crossing untraversable terrain |\n"
         << "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
      for (const auto& name : presets) {
        const auto& rs = runs[mode][name];
        std::vector<double> tot, ph[3], ex, tae;
        int ok = 0, crossing = 0;
        for (const Run& r : rs) {
          tot.push_back(r.total_ms);
          tae.push_back(static_cast<double>(r.ta));
          for (int p = 0; p < 3; ++p)
            if (std::isfinite(r.phase_ms[p])) ph[p].push_back(r.phase_ms[p]);
          if (r.outcome == PlanOutcome::Success) {
            ++ok;
            ex.push_back(r.excess);
            crossing += !r.edges_valid;
          }
        }
        md << "| " << name << " | " << fmt(static_cast<double>(ok) / rs.size(), 3) << " | **" << fmt(percentile(tot, 0.5))
           << " ms** | " << fmt(percentile(tot, 0.95)) << " ms | ";
        for (int p = 0; p < 3; ++p) md << fmt(percentile(ph[p], 0.5)) << " / " << fmt(percentile(ph[p], 0.95)) << " ms | ";
        md << fmt(percentile(ex, 0.5), 2) << " m | " << fmt(percentile(tae, 0.5), 0) << " | " << crossing << " of " << ok
           << " |\n";
      }
      md << "\n";
    };
    md << "## Planning, edges checked (default), " << missions.size() << " missions of " << distance << " m\n\n";
    table(0);
    if (paper) {
      md << "## Planning, paper mode (TA at waypoints only), same missions and seeds\n\n";
      table(1);
    }
    // What a caller gets without options (the default profile) beside the paper's planner:
    // PS3, the same missions and seeds, the profiles alternating mission by mission so that a
    // busy machine slows both alike.
    {
      std::vector<const VehicleProfile*> profiles;
      std::stringstream ss(args.get("profiles").value_or("husky-paper,husky"));
      for (std::string n; std::getline(ss, n, ',');) {
        const VehicleProfile* p = find_builtin_profile(n);
        if (!p) throw InputError("--profiles", "unknown built-in profile '" + n + "'");
        profiles.push_back(p);
      }
      std::vector<std::vector<Run>> by(profiles.size());
      std::vector<std::vector<double>> lengths(profiles.size());
      for (std::size_t i = 0; i < missions.size(); ++i)
        for (std::size_t k = 0; k < profiles.size(); ++k) {
          PlanRequest req;
          profiles[k]->apply_to(req);
          req.start = {missions[i].sx, missions[i].sy};
          req.goal = {missions[i].gx, missions[i].gy};
          req.params = *find_parameter_set("PS3");
          req.seed = 1000 + i;
          const PlanResult res = plan(map, req);
          Run r{res.outcome, res.time_ms};
          r.ta = res.ta_evaluations;
          by[k].push_back(r);
          if (res.outcome == PlanOutcome::Success) lengths[k].push_back(res.path_length);
          if ((i + 1) % 25 == 0 && k + 1 == profiles.size())
            std::fprintf(stderr, "bench: profiles %zu/%zu\n", i + 1, missions.size());
        }
      md << "## PS3 with each vehicle profile (no other option), " << missions.size() << " missions of " << distance
         << " m, profiles alternating\n\n| profile | SR | median PT | p95 PT | median PT / first profile's | median TA evals | "
            "median planned length |\n|---|---:|---:|---:|---:|---:|---:|\n";
      double first_median = 0;
      for (std::size_t k = 0; k < profiles.size(); ++k) {
        std::vector<double> tot, tae;
        int ok = 0;
        for (const Run& r : by[k]) {
          tot.push_back(r.total_ms);
          tae.push_back(static_cast<double>(r.ta));
          ok += r.outcome == PlanOutcome::Success;
        }
        const double med = percentile(tot, 0.5);
        if (k == 0) first_median = med;
        md << "| " << profiles[k]->name << " | " << fmt(static_cast<double>(ok) / by[k].size(), 3) << " | **" << fmt(med)
           << " ms** | " << fmt(percentile(tot, 0.95)) << " ms | " << fmt(med / first_median, 2) << " | "
           << fmt(percentile(tae, 0.5), 0) << " | " << fmt(percentile(lengths[k], 0.5), 2) << " m |\n";
      }
      md << "\n";
    }
    const std::string report = md.str();
    std::fputs(report.c_str(), stdout);
    if (auto out = args.get("out")) std::ofstream(*out) << report;
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-bench-planner: error: %s\n", e.what());
    return 2;
  }
}
