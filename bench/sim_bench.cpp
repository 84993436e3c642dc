// muons-bench-sim: how fast the simulated Husky runs on a 100 m x 100 m terrain (a multiple
// of real time, one core), and the wall time of whole trials (plan over gRPC + drive; map
// upload excluded). Starts its own muons-server.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <thread>

#include "report.hpp"
#include "../tests/support/server_process.hpp"
#include "capability.hpp"
#include "cli_args.hpp"
#include "missions.hpp"
#include "trial.hpp"
#include "world.hpp"

namespace {

using namespace muons;
using namespace muons::sim;
using Clock = std::chrono::steady_clock;
using bench::fmt;
double s_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

int main(int argc, char** argv) {
  try {
    cli::Args args(argc, argv, {"terrain", "size", "cache-dir", "seeds", "baseline"}, {"capability"});
    if (args.flag("capability")) {
      // What the simulated Husky drives, beside the limits each vehicle profile gives TA.
      const auto t0 = Clock::now();
      const VehicleCapability c = measure_capability();
      const double s = s_since(t0);
      std::printf("Machine: %s, %u hardware threads; measured in %.1f s.\n\n%s", bench::cpu_model().c_str(),
                  std::thread::hardware_concurrency(), s, capability_table(c, VehicleModel{}, measured_vehicle(c)).c_str());
      return 0;
    }
    if (auto b = args.get("baseline")) {
      // Straight-line success rate per terrain preset over N random missions: what the
      // presets' amplitudes are calibrated against (the paper: 0.75 at D 2.45, 0.5 at 2.6).
      const int n = static_cast<int>(cli::parse_int("--baseline", *b, 1, 100000));
      std::printf("| terrain | D | straight-line SR over %d missions | rolled over | stuck | other |\n|---|---:|---:|---:|---:|---:|\n", n);
      for (const std::string& t : terrain_preset_names()) {
        WorldSpec spec = world_preset(t);
        spec.missions.count = n;  // the first five are the named missions, as in a campaign's baseline
        const World w = make_world(spec, args.get("cache-dir").value_or("muons-sim-cache"));
        const Heightmap& h = w.terrain;
        int ok = 0, rolled = 0, stuck = 0, other = 0;
        for (const Mission& m : w.missions) {
          Husky husky(h);
          husky.place(m.sx, m.sy, std::atan2(m.gy - m.sy, m.gx - m.sx));
          const DriveOutcome o = drive_path(husky, h, {{m.sx, m.sy}, {m.gx, m.gy}}).outcome;
          ok += o == DriveOutcome::Success;
          rolled += o == DriveOutcome::RolledOver;
          stuck += o == DriveOutcome::Stuck;
          other += o == DriveOutcome::TimedOut || o == DriveOutcome::LeftMap;
        }
        std::printf("| %s | %.2f | %.2f | %d | %d | %d |\n", t.c_str(), spec.terrain.layers[0].D, static_cast<double>(ok) / n,
                    rolled, stuck, other);
      }
      return 0;
    }
    const std::string terrain = args.get("terrain").value_or("T1");
    const double size = args.get("size") ? cli::parse_positive("--size", *args.get("size"), "m") : 100;
    const int seeds = args.get("seeds") ? cli::parse_int("--seeds", *args.get("seeds"), 1, 1000) : 4;
    const std::string cache = args.get("cache-dir").value_or("muons-sim-cache");
    const auto t_world = Clock::now();
    const World world = make_world(world_preset(terrain, size), cache, [](const std::string& l) { std::fprintf(stderr, "%s\n", l.c_str()); });
    const double world_s = s_since(t_world);
    const std::string work = (std::filesystem::temp_directory_path() / ("muons-bench-sim-" + std::to_string(getpid()))).string();
    test::ServerProcess server(work);
    PlanningClient client(server.address());
    const auto t_up = Clock::now();
    const std::string map_id = client.ensure_map(world);
    const double upload_s = s_since(t_up);

    // The Husky alone: the straight segment of every mission, timed without construction.
    double sim_s = 0, wall_s = 0, build_s = 0;
    for (const Mission& m : world.missions) {
      auto t0 = Clock::now();
      Husky husky(world.terrain);
      husky.place(m.sx, m.sy, std::atan2(m.gy - m.sy, m.gx - m.sx));
      build_s += s_since(t0);
      t0 = Clock::now();
      const DriveResult r = drive_path(husky, world.terrain, {{m.sx, m.sy}, {m.gx, m.gy}});
      wall_s += s_since(t0);
      sim_s += r.time_s;
    }
    // Whole trials.
    std::vector<double> trial_s, plan_ms, drive_ms;
    int ok = 0, n = 0;
    for (int seed = 1; seed <= seeds; ++seed)
      for (int m = 1; m <= static_cast<int>(world.missions.size()); ++m) {
        TrialRequest req;
        req.seed = seed;
        const auto t0 = Clock::now();
        const TrialRecord r = run_trial(client, world, map_id, m, req);
        trial_s.push_back(s_since(t0));
        plan_ms.push_back(r.plan_wall_ms);
        drive_ms.push_back(r.drive_wall_ms);
        ok += r.outcome == "success";
        ++n;
      }
    double total = 0;
    for (double t : trial_s) total += t;
    const double mean = total / trial_s.size();
    std::ostringstream md;
    md << "Machine: " << bench::cpu_model() << ", " << std::thread::hardware_concurrency() << " hardware threads. Terrain "
       << terrain << ", " << size << " x " << size << " m at 0.1 m (" << world.terrain.nx << " x " << world.terrain.ny
       << " DEM cells as one DART heightmap), Husky time step 4 ms.\n\n"
       << "| measure | value |\n|---|---:|\n"
       << "| terrain + missions + lidar map (first time; then cached) | " << fmt(world_s) << " s |\n"
       << "| map upload (excluded below) | " << fmt(upload_s) << " s |\n"
       << "| Husky speed, one core (" << world.missions.size() << " straight drives, " << fmt(sim_s) << " s simulated) | **"
       << fmt(sim_s / wall_s, 0) << "x real time** |\n"
       << "| Husky + heightmap construction per trial | " << fmt(1000 * build_s / world.missions.size(), 0) << " ms |\n"
       << "| whole trial, PS3 (plan over gRPC + build + drive), mean of " << n << " | **" << fmt(mean, 2) << " s** (median "
       << fmt(bench::percentile(trial_s, 0.5), 2) << " s; plan " << fmt(bench::percentile(plan_ms, 0.5), 0) << " ms, drive "
       << fmt(bench::percentile(drive_ms, 0.5), 0) << " ms median) |\n"
       << "| trials succeeded | " << ok << " of " << n << " |\n"
       << "| the paper's 30,000 trials at this rate, 2 trials in parallel on 2 cores | **" << fmt(30000 * mean / 2 / 3600, 1)
       << " h** |\n";
    server.stop();
    std::filesystem::remove_all(work);
    std::fputs(md.str().c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-bench-sim: error: %s\n", e.what());
    return 1;
  }
}
