// muons-sim: the simulation client. Generates terrains and their lidar maps, lists missions,
// runs trials against a muons-server, and draws pictures.
#include <signal.h>
#include <spawn.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <thread>
#include <fstream>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>

#include "campaign.hpp"
#include "capability.hpp"
#include "cli_args.hpp"
#include "dry_run.hpp"
#include "muons/error.hpp"
#include "muons/planner.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/region_assessment.hpp"
#include "muons/vehicle_profile.hpp"
#include "path_drive.hpp"
#include "picture.hpp"
#include "trial.hpp"
#include "trial_claims.hpp"
#include "world.hpp"

namespace {

using namespace muons;
using namespace muons::sim;

// The environment variable through which campaign workers learn the pid of the process that
// started them.
constexpr const char* kParentVariable = "MUONS_SIM_CAMPAIGN_PARENT";

const char* kUsage = R"(usage: muons-sim COMMAND [options]
The simulation client: fractal terrains, lidar maps, missions and Husky trials.
commands:
  map       make a terrain and its lidar map (cached) and print their statistics
  missions  list a terrain's missions
  trial     plan one mission through muons-server and drive it with the Husky
  picture   draw a terrain with its missions (and a trial's paths) as PNG
  drive     drive given paths (--paths-file FILE) with the Husky on the terrain (--on-map: on the
            dry runs' heightmap of the lidar map) and print each outcome; no server
  capability  measure what the simulated Husky drives (steps, bumps, slopes) and print the
            measured vehicle profile beside the paper's limits
  campaign FILE   run a campaign (JSON; see sim/campaigns/ and docs/CAMPAIGNS.md)
  merge IN...     merge shard results files into --out
options:
  --terrain T1|T2|T3      the terrain (default T1)
  --terrain-seed K        the terrain's realization: 0 (default) the preset's own surface, K > 0
                          another surface of the same class
  --missions N            missions drawn on the terrain (default 5; trial: at least --mission)
  --separation M          no two starts, and no two goals, closer than M m (default 10)
  --threads N             worker threads for scans and searches (default: all cores; the
                          results do not depend on it)
  --embree-config S       Embree's device configuration, e.g. max_isa=sse2 (maps do not depend on it)
  --size M                terrain side in metres (default 100)
  --distance M            start-goal distance of the missions (default 35)
  --cache-dir DIR         where lidar maps are kept (default ./muons-sim-cache)
  --out FILE              map: copy the map PCD there; trial: write the JSON record; picture: the PNG
  --truth-out FILE        map: write the ground truth there too, the terrain's heightmap as a point
                          cloud (one point per cell, the map's frame; .pcd, .ply or .xyz), e.g. to
                          check paths with muons-plan on what the lidar map does not show
trial:
  --mission N             1..the missions drawn
  --params PS3 | --param-values r_bi,k,r_rrt,alpha,n_max,d_max,d_min
  --seed N                planner seed (default 0)
  --straight-line         drive the straight segment instead (the baseline)
  --paper-mode            the planner checks waypoints only
  --goal-tolerance M      plan to the nearest traversable pose within M m when the goal fails TA
  --vehicle NAME|FILE     plan for this vehicle profile of the server (e.g. husky, the service's
                          default; a profile file is stored on the server first): the request names
                          it and carries only the options given here, and the vehicle flags below
  --length M --width M --roll-limit RAD --pitch-min RAD --pitch-max RAD --roughness-limit M
  --ground-clearance M --patch-band M --body-height M   with --vehicle: override one field
  --vehicle-profile P     paper (default: the paper's limits) or measured (the simulated Husky's)
  --measured-margin F     the measured profile's margin on the Husky's figures (default 0.8)
  --rough-climb           the measured profile with TA's rough-climb criterion (climbs get
                          shallower with roughness, as the Husky's washboard ramp measures it)
  --partial-extensions    Bi-RRT keeps the drivable beginning of a blocked extension (not the paper's)
  --allow-untraversable-start  the vehicle's own footprint at the start passes whatever TA says (not the paper's)
  --no-capability-search  with --vehicle: no second search at the profile's capability after NO_PATH
  --birrt-iterations N    Bi-RRT's iteration cap before no_path (default: the planner's 20000)
  --birrt-focus N         after the cap, N more iterations where the trees came nearest (default:
                          the profile's; husky 20000, the paper's 0)
  --tracking-margin M     ground M m beside the footprint must pass roughness and obstacle checks too
  --drift-margin M        the vehicle displaced M m to either side of each pose must pass TA too
  --slide-per-roll S      ... and displaced S x |roll| m downhill (m per rad; 0: off)
  --ta-cost-limit C       a pose's mean of roll, pitch and roughness over their limits must not exceed C
  --refine-time S         after the three phases, however long they took, refine for at most S s
  --refine-evaluations N  refine for at most N TA evaluations (the same path on any machine)
  --w-turn W              the refinement's turn cost: W m per rad of heading change (default 0)
  --w-terrain W           the refinement's terrain cost: a metre costs 1 + W x its TA cost (default 0)
  --dry-run-plans N       dry-run each plan on the map (the Husky and a weaker twin) and ask for
                          up to N plans until one passes (default 0: drive the first plan as it comes)
  --dry-run-friction F    the weaker twin's tyre-ground friction in the dry runs (default 0.8)
  --dry-run-offsets D,... the dry runs also drive from starts D m to either side of the plan's
                          first segment (each in (0, 0.5]; default none)
  --dry-run-min-progress M  a dry run also fails where the Husky covers less than M m in some
                          3 s (in [0, 3); default 0: only a stall fails one)
  --dry-run-sharpen S     a plan that passes its dry runs drives them again on the map's
                          heightmap sharpened by S (in [0, 2]; 1: the map's blur undone; default 0)
  --dry-run-keep-out R    each failed dry run adds a keep-out zone of R m where its Husky stopped
                          or tipped, kept out of by the next plans (in [0, 5]; default 0: none)
  --dry-run-every-drive   the dry runs make every drive, none skipped after a failure, and the
                          plan that passed most is driven (default: stop at the first failure)
  --dry-run-cautious-margin M  each plan after one whose dry runs failed is asked first for the
                          measured Husky at M of its capability (in (0, 1]; default 0: off)
  --dry-run-hole-fill F   how the dry runs' heightmap fills lidar shadows: mean (default, from
                          the known rim's mean) or lowest (from its lowest)
  --drive-recoveries N    where the drive stalls the Husky backs up 1 m and tracks the path again,
                          up to N times (in [0, 10]; default 0: a stall ends the trial stuck,
                          as in the paper; never in dry runs)
  --live-scans M          live mapping: every M m the Husky's lidar scans, the scan updates the
                          trial's own copy of the map on the server and the Husky plans again
                          from where it is (0 or in [1, 1000]; default 0: off)
  --server ADDR           muons-server (default 127.0.0.1:50051, or MUONS_SERVER)
  --token TOKEN           bearer token (or MUONS_TOKEN)
  --paths                 include the planned path and the driven trajectory in the JSON
drive:
  --paths-file FILE       the paths: a muons-plan --out result, a JSON array of [x, y], or JSON
                          lines of {"key": ..., "waypoints": [[x, y], ...]} (a campaign's paths file)
  --on-map                drive on the dry runs' heightmap of the lidar map instead of the terrain
                          (with --dry-run-sharpen S: on that heightmap sharpened by S; with
                          --dry-run-hole-fill lowest: its shadows filled from their lowest rim)
  --json                  print the JSON record instead of a summary
  --drive-recoveries N    back out of up to N stalls per drive, as a trial with it does
  --speed-scale F         the tracker's speed times F, in [0.5, 2] (default 1): drives over rough
                          ground are chaotic, so replays at 0.98-1.02 tell a sure outcome from a draw
  --trajectory            with --json: each record also holds the driven trajectory ([x, y, z]
                          of the Husky's base every 0.1 s)
picture:
  --trial FILE            a trial's JSON (written with --paths) whose paths to draw
  --ta                    tint the ground TA refuses on the lidar map (worst over 8 headings)
  --ta-vehicle NAME|FILE  ... for this vehicle profile (default husky; implies --ta)
  --ta-resolution M       ... on cells of M metres (default 0.5)
campaign:
  --results FILE          results CSV, appended to and resumed (default results.csv)
  --jobs N                worker processes running trials in parallel (default 1)
  --quiet                 no progress output
  --shard I/N             run only trials with index % N == I (for many machines)
  --server, --token, --cache-dir as above
exit status: 0 ok (trial: success), 1 the trial failed, 2 bad input, 3 error (e.g. no server)
)";

void progress(const std::string& line) { std::fprintf(stderr, "muons-sim: %s\n", line.c_str()); }

// The [[x, y, z], ...] array after "key": in a trial record.
std::vector<Eigen::Vector3d> read_path(const std::string& json, const std::string& key) {
  std::vector<Eigen::Vector3d> out;
  auto at = json.find("\"" + key + "\": [");
  if (at == std::string::npos) return out;
  std::size_t i = json.find('[', at) + 1;
  while (i < json.size() && json[i] != ']') {
    const std::size_t open = json.find('[', i), close = json.find(']', open);
    if (open == std::string::npos || close == std::string::npos) break;
    std::stringstream ss(json.substr(open + 1, close - open - 1));
    double x, y, z;
    char c;
    if (ss >> x >> c >> y >> c >> z) out.emplace_back(x, y, z);
    i = close + 1;
    while (i < json.size() && (json[i] == ',' || json[i] == ' ')) ++i;
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (cli::print_version_if_asked(argc, argv, "muons-sim")) return 0;
    if (cli::wants_help(argc, argv)) {
      std::cout << kUsage;
      return 0;
    }
    std::set<std::string> value_options{"terrain", "size", "distance", "cache-dir", "out", "mission", "params", "param-values", "seed", "server",
                 "token", "trial", "results", "jobs", "shard", "claims", "goal-tolerance", "vehicle-profile", "birrt-iterations", "birrt-focus", "tracking-margin", "refine-time", "refine-evaluations",
                 "w-turn", "w-terrain", "dry-run-plans", "dry-run-friction", "dry-run-offsets", "dry-run-min-progress", "dry-run-sharpen", "dry-run-keep-out", "dry-run-cautious-margin", "dry-run-hole-fill", "drive-recoveries", "live-scans", "terrain-seed", "missions", "separation", "threads", "embree-config", "drift-margin", "measured-margin",
                 "ta-vehicle", "ta-resolution", "paths-file", "truth-out", "speed-scale"};
    value_options.merge(cli::vehicle_options());  // --vehicle NAME|FILE and a flag per vehicle field
    cli::Args a(argc, argv, value_options,
                {"straight-line", "paper-mode", "partial-extensions", "allow-untraversable-start", "no-capability-search", "dry-run-every-drive", "paths", "json", "trajectory", "quiet", "worker",
                 "rough-climb", "ta", "on-map"}, true);
    if (a.positional().empty()) throw InputError("command", "give one of map, missions, trial, picture, campaign, merge");
    // The thread count changes how fast, never what: maps, missions and rows are the same.
    std::optional<tbb::global_control> threads;
    if (auto v = a.get("threads"))
      threads.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(cli::parse_int("--threads", *v, 1, 1024)));
    const std::string cmd = a.positional()[0];
    // An output in a directory that is not there fails now, not after minutes of scanning.
    for (const char* o : {"out", "truth-out", "results"})
      if (auto v = a.get(o)) {
        const std::filesystem::path dir = std::filesystem::path(*v).parent_path();
        if (!dir.empty() && !std::filesystem::is_directory(dir))
          throw InputError(std::string("--") + o, "no directory " + dir.string() + " to write " + *v + " in");
      }
    // Stall recoveries of the drive a trial judges, and of each drive a replay makes.
    int recoveries = 0;
    if (auto v = a.get("drive-recoveries"))
      recoveries = static_cast<int>(cli::parse_int("--drive-recoveries", *v, 0, DriveOptions::StallRecovery::kMaxAttempts));
    const char* env_server = std::getenv("MUONS_SERVER");
    const char* env_token = std::getenv("MUONS_TOKEN");
    if (cmd == "campaign") {
      if (a.positional().size() != 2) throw InputError("campaign", "needs one campaign FILE");
      const CampaignPlan plan = load_campaign(a.positional()[1]);
      CampaignRun run;
      run.results = a.get("results").value_or("results.csv");
      run.server = a.get("server").value_or(env_server ? env_server : "");
      run.token = a.get("token").value_or(env_token ? env_token : "");
      run.cache_dir = a.get("cache-dir").value_or("muons-sim-cache");
      if (auto sh = a.get("shard")) {
        const auto slash = sh->find('/');
        if (slash == std::string::npos) throw InputError("--shard", "must be I/N, e.g. 0/4");
        run.shard = static_cast<int>(cli::parse_int("--shard", sh->substr(0, slash)));
        run.shards = static_cast<int>(cli::parse_int("--shard", sh->substr(slash + 1)));
      }
      const int jobs = a.get("jobs") ? static_cast<int>(cli::parse_int("--jobs", *a.get("jobs"))) : 1;
      if (jobs < 1 || jobs > 64) throw InputError("--jobs", "must be in [1, 64]");
      run.progress = !a.flag("quiet");
      run.worker = a.flag("worker");  // set by --jobs for the processes it starts
      run.claims = a.get("claims").value_or("");  // set by --jobs too: the workers' shared counter
      if (run.worker) {
        // A worker ends with the process that started it (killed or not): otherwise a killed
        // campaign would go on planning and driving unseen, appending rows to its results.
        // That process names itself in kParentVariable (it may be pid 1, in a container).
        prctl(PR_SET_PDEATHSIG, SIGTERM);
        const char* parent = std::getenv(kParentVariable);
        if (parent && std::to_string(getppid()) != parent) return 3;  // it is already gone
      }
      if (run.progress)
        std::fprintf(stderr, "muons-sim: campaign %s: %zu trials (%zu parameter sets incl. baseline), shard %d/%d, %d jobs\n",
                     plan.name.c_str(), plan.trials.size(), plan.sets.size(), run.shard, run.shards, jobs);
      if (jobs == 1) {
        const CampaignSummary s = run_campaign(plan, run);
        if (run.progress)
          std::printf("campaign %s: %zu trials in this shard, %zu already done, %zu run (%zu succeeded) in %.0f s -> %s\n",
                      plan.name.c_str(), s.in_shard, s.already_done, s.ran, s.succeeded, s.seconds, run.results.c_str());
        return 0;
      }
      // N worker processes on this shard, each taking its next trial from a shared counter.
      prepare_campaign(plan, run);
      setenv(kParentVariable, std::to_string(getpid()).c_str(), 1);
      const TrialClaims claims = TrialClaims::create();
      std::vector<pid_t> workers;
      for (int j = 0; j < jobs; ++j) {
        std::vector<std::string> args = {"/proc/self/exe", "campaign", a.positional()[1], "--results", run.results,
                                         "--cache-dir", run.cache_dir, "--quiet", "--worker", "--claims", claims.path(),
                                         "--shard", std::to_string(run.shard) + "/" + std::to_string(run.shards)};
        if (!run.server.empty()) args.insert(args.end(), {"--server", run.server});
        if (!run.token.empty()) args.insert(args.end(), {"--token", run.token});
        std::vector<char*> argv2;
        for (auto& s2 : args) argv2.push_back(s2.data());
        argv2.push_back(nullptr);
        pid_t pid = 0;
        if (posix_spawn(&pid, "/proc/self/exe", nullptr, nullptr, argv2.data(), environ) != 0)
          throw std::runtime_error("cannot start a campaign worker");
        workers.push_back(pid);
      }
      const auto t0 = std::chrono::steady_clock::now();
      std::size_t in_shard = 0;
      for (std::size_t k = 0; k < plan.trials.size(); ++k) in_shard += static_cast<int>(k % run.shards) == run.shard;

      int failed = 0;
      for (std::size_t alive = workers.size(); alive > 0;) {
        for (pid_t& pid : workers) {
          int status = 0;
          if (pid > 0 && waitpid(pid, &status, WNOHANG) == pid) {
            failed += !(WIFEXITED(status) && WEXITSTATUS(status) == 0);
            pid = -1;
            --alive;
          }
        }
        const ResultsTally t = tally_results(run.results);
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::fprintf(stderr, "%s%zu rows in %s, %s, %d workers running, %dm%02ds%s", isatty(2) ? "\r" : "", t.rows,
                     run.results.c_str(), t.line().c_str(), static_cast<int>(alive), static_cast<int>(el) / 60,
                     static_cast<int>(el) % 60, isatty(2) && alive ? "" : "\n");
        if (alive) std::this_thread::sleep_for(std::chrono::seconds(isatty(2) ? 1 : 10));
      }
      const ResultsTally t = tally_results(run.results);
      std::printf("campaign %s: %zu trials in this shard; results hold %zu rows (%zu succeeded) -> %s\n", plan.name.c_str(),
                  in_shard, t.rows, t.planned_ok + t.straight_ok, run.results.c_str());
      if (failed) throw std::runtime_error(std::to_string(failed) + " campaign workers failed; rerun to resume");
      return 0;
    }
    if (cmd == "merge") {
      std::vector<std::string> inputs(a.positional().begin() + 1, a.positional().end());
      if (inputs.empty()) throw InputError("merge", "name the shard files to merge");
      merge_results(inputs, a.require("out"));
      return 0;
    }
    if (a.positional().size() != 1) throw InputError("command", "takes no further arguments: " + a.positional()[1]);
    if (cmd == "capability") {
      progress("driving the Husky over steps, a bump and ramps...");
      const VehicleCapability c = measure_capability();
      std::printf("%s", capability_table(c, VehicleModel{}, measured_vehicle(c)).c_str());
      return 0;
    }
    // 0 stands for the preset's own value below: a given value must be a real one.
    const double size = a.get("size") ? cli::parse_positive("--size", *a.get("size"), "m") : 0;
    const double distance = a.get("distance") ? cli::parse_positive("--distance", *a.get("distance"), "m") : 0;
    const uint64_t terrain_seed = a.get("terrain-seed") ? cli::parse_seed("--terrain-seed", *a.get("terrain-seed")) : 0;
    WorldSpec spec = world_preset(a.get("terrain").value_or("T1"), size, distance, terrain_seed);
    if (auto v = a.get("missions")) spec.missions.count = static_cast<int>(cli::parse_int("--missions", *v, 1, 10000));
    // A trial of mission N draws at least N (the first N of any larger draw are the same).
    if (auto m = a.get("mission"); m && cmd == "trial" && !a.get("missions"))
      spec.missions.count = std::max(spec.missions.count, static_cast<int>(cli::parse_int("--mission", *m, 1, 10000)));
    if (auto v = a.get("separation")) {
      spec.missions.min_separation = cli::parse_double("--separation", *v);
      if (!(spec.missions.min_separation >= 0)) throw InputError("--separation", "must be >= 0 (m)");
    }
    if (auto v = a.get("embree-config")) spec.lidar.embree_config = *v;
    const std::string cache = a.get("cache-dir").value_or("muons-sim-cache");
    if (auto out = a.get("truth-out")) {  // refused before the scan, not after it
      if (cmd != "map") throw InputError("--truth-out", "only the map command writes the ground truth");
      const std::string ext = std::filesystem::path(*out).extension().string();
      if (ext != ".pcd" && ext != ".ply" && ext != ".xyz")
        throw InputError("--truth-out", "must end in .pcd, .ply or .xyz, got '" + *out + "'");
    }

    if (cmd == "missions") {
      const World w = make_world(spec, cache, progress);
      for (const Mission& m : w.missions)
        std::printf("M%d  start (%.2f, %.2f)  goal (%.2f, %.2f)  %.1f m, reference path %.1f m\n", m.index, m.sx, m.sy, m.gx,
                    m.gy, m.distance(), m.reference_length);
      const MissionDraw& d = w.draw;
      std::printf("%s: %zu missions from %ld candidates (refused: %ld goal off the map, %ld wrong class, %ld within %.1f m of "
                  "another start or goal, %ld not joined on the ground truth); they reach %.0f %% of the map's 10 m blocks "
                  "with low ground\n",
                  w.label.c_str(), w.missions.size(), d.candidates, d.off_map, d.class_refused, d.too_close,
                  spec.missions.min_separation, d.refused, 100 * mission_coverage(w.terrain, w.missions, spec.missions.classes));
      return 0;
    }
    // A trial's options are checked before its world is made (a scan takes a while).
    TrialRequest req;
    int mission = 0;
    if (cmd == "trial") {
      mission = static_cast<int>(cli::parse_int("--mission", a.require("mission")));
      if (auto v = a.get("param-values")) {
        const auto p = cli::parse_list("--param-values", *v, 7, 7);
        req.values = PlannerParameters{p[0], p[1], p[2], p[3], p[4], p[5], p[6]};
        req.values->validate();
      } else {
        req.preset = a.get("params").value_or(kDefaultParameterSet);
        if (!find_parameter_set(req.preset)) throw InputError("--params", "unknown parameter set '" + req.preset + "'");
      }
      if (auto s = a.get("seed")) req.seed = cli::parse_seed("--seed", *s);
      req.straight_line = a.flag("straight-line");
      req.paper_mode = a.flag("paper-mode");
      req.partial_extensions = a.flag("partial-extensions");
      req.allow_untraversable_start = a.flag("allow-untraversable-start");
      if (auto v = a.get("refine-time")) {
        req.refine_time_s = cli::parse_double("--refine-time", *v);
        PlanOptions::validate_refine_time(req.refine_time_s, "--refine-time");
      }
      if (auto v = a.get("refine-evaluations"))
        req.refine_evaluations =
            cli::parse_int("--refine-evaluations", *v, 0, PlanOptions::kMaxRefineEvaluations);
      if (auto v = a.get("w-turn")) {
        req.w_turn = cli::parse_double("--w-turn", *v);
        PlanOptions::validate_turn_weight(req.w_turn, "--w-turn");
      }
      if (auto v = a.get("w-terrain")) {
        req.w_terrain = cli::parse_double("--w-terrain", *v);
        PlanOptions::validate_terrain_weight(req.w_terrain, "--w-terrain");
      }
      if (auto v = a.get("dry-run-plans"))
        req.dry_run_plans = static_cast<int>(cli::parse_int("--dry-run-plans", *v, 0, TrialRequest::kMaxDryRunPlans));
      if (auto v = a.get("dry-run-friction")) {
        const double f = cli::parse_double("--dry-run-friction", *v);
        if (f == 0) throw InputError("--dry-run-friction", "must be in (0, 1]");
        TrialRequest::validate_weak_friction(f, "--dry-run-friction");
        TrialRequest::require_dry_runs(true, req.dry_run_plans, "--dry-run-friction", "--dry-run-plans");
        req.dry_run_weak_friction = f;
      }
      if (auto v = a.get("dry-run-offsets")) {
        req.dry_run_start_offsets = cli::parse_list("--dry-run-offsets", *v, 1, 8);
        TrialRequest::validate_start_offsets(req.dry_run_start_offsets, "--dry-run-offsets");
        TrialRequest::require_dry_runs(true, req.dry_run_plans, "--dry-run-offsets", "--dry-run-plans");
      }
      if (auto v = a.get("dry-run-min-progress")) {
        req.dry_run_min_progress = cli::parse_double("--dry-run-min-progress", *v);
        req.validate_min_progress(req.dry_run_min_progress, "--dry-run-min-progress");
        TrialRequest::require_dry_runs(true, req.dry_run_plans, "--dry-run-min-progress", "--dry-run-plans");
      }
      if (auto v = a.get("live-scans")) {
        req.live_scan_every = cli::parse_double("--live-scans", *v);
        TrialRequest::validate_live_scan_every(req.live_scan_every, "--live-scans");
        if (req.straight_line && req.live_scan_every > 0)
          throw InputError("--live-scans", "needs a planned trial (the straight line plans nothing)");
      }
      if (auto v = a.get("dry-run-keep-out")) {
        req.dry_run_keep_out = cli::parse_double("--dry-run-keep-out", *v);
        TrialRequest::validate_keep_out(req.dry_run_keep_out, "--dry-run-keep-out");
        TrialRequest::require_dry_runs(true, req.dry_run_plans, "--dry-run-keep-out", "--dry-run-plans");
      }
      if (auto v = a.get("dry-run-sharpen")) {
        req.dry_run_sharpen = cli::parse_double("--dry-run-sharpen", *v);
        TrialRequest::validate_sharpen(req.dry_run_sharpen, "--dry-run-sharpen");
        TrialRequest::require_dry_runs(true, req.dry_run_plans, "--dry-run-sharpen", "--dry-run-plans");
      }
      if (auto v = a.get("dry-run-cautious-margin")) {
        const double margin = cli::parse_double("--dry-run-cautious-margin", *v);
        TrialRequest::validate_cautious_margin(margin, "--dry-run-cautious-margin");
        TrialRequest::require_dry_runs(margin > 0, req.dry_run_plans, "--dry-run-cautious-margin", "--dry-run-plans");
        if (margin > 0) req.dry_run_cautious_vehicle = measured_vehicle(cached_capability(cache), margin);
      }
      if (auto v = a.get("dry-run-hole-fill")) {
        req.dry_run_hole_fill = parse_hole_fill(*v, "--dry-run-hole-fill");
        TrialRequest::require_dry_runs(req.dry_run_hole_fill != HoleFill::Mean, req.dry_run_plans, "--dry-run-hole-fill",
                                       "--dry-run-plans");
      }
      req.drive.recovery.attempts = recoveries;
      req.dry_run_every_drive = a.flag("dry-run-every-drive");
      TrialRequest::require_dry_runs(req.dry_run_every_drive, req.dry_run_plans, "--dry-run-every-drive",
                                     "--dry-run-plans");
      if (auto v = a.get("birrt-iterations"))
        req.birrt_max_iterations = static_cast<int>(cli::parse_int("--birrt-iterations", *v, 1, PlanOptions::kMaxBirrtIterations));
      if (auto v = a.get("birrt-focus"))
        req.birrt_focus_iterations = static_cast<int>(cli::parse_int("--birrt-focus", *v, 0, PlanOptions::kMaxBirrtIterations));
      if (auto v = a.get("goal-tolerance")) {
        req.goal_tolerance_m = cli::parse_double("--goal-tolerance", *v);
        if (req.goal_tolerance_m < 0) throw InputError("--goal-tolerance", "must be >= 0 (m)");
      }
      if (auto v = a.get("vehicle")) {
        for (const char* other : {"vehicle-profile", "measured-margin"})
          if (a.get(other)) throw InputError(std::string("--") + other, "with --vehicle the vehicle is the server's profile '" + *v + "'");
        if (a.flag("rough-climb")) throw InputError("--rough-climb", "with --vehicle the vehicle is the server's profile '" + *v + "'");
        if (v->empty()) throw InputError("--vehicle", "needs a profile name the server knows (muons-client profiles) or a profile file");
        req.server_profile = *v;
        req.no_capability_search = a.flag("no-capability-search");
        if (std::ifstream(*v).good()) {  // a profile file: stored on the server, then named
          const VehicleProfile p = cli::vehicle_profile_arg(*v);
          PlanningClient(a.get("server").value_or(env_server ? env_server : "127.0.0.1:50051"),
                         a.get("token").value_or(env_token ? env_token : ""))
              .put_profile(p);
          req.server_profile = p.name;
        }
        for (const cli::VehicleFlag& f : cli::vehicle_flags())
          if (auto value = a.get(f.flag)) {
            std::string name = f.flag;
            for (char& ch : name) ch = ch == '-' ? '_' : ch;
            req.vehicle_fields.emplace_back(name, cli::parse_double(std::string("--") + f.flag, *value));
          }
      } else {
        for (const cli::VehicleFlag& f : cli::vehicle_flags())
          if (a.get(f.flag) && std::string(f.flag) != "tracking-margin" && std::string(f.flag) != "drift-margin" &&
              std::string(f.flag) != "ta-cost-limit" && std::string(f.flag) != "slide-per-roll")
            throw InputError(std::string("--") + f.flag, "overrides a field of the server's profile: give --vehicle NAME|FILE too");
        if (a.flag("no-capability-search"))
          throw InputError("--no-capability-search", "needs --vehicle NAME|FILE (the server's profile holds the capability)");
      }
      const std::string profile = a.get("vehicle-profile").value_or("paper");
      if (profile != "paper" && profile != "measured")
        throw InputError("--vehicle-profile", "must be paper or measured, got '" + profile + "'");
      if (profile != "measured" && (a.get("measured-margin") || a.flag("rough-climb")))
        throw InputError(a.flag("rough-climb") ? "--rough-climb" : "--measured-margin", "needs --vehicle-profile measured");
      if (profile == "measured") {
        const double margin = a.get("measured-margin") ? cli::parse_double("--measured-margin", *a.get("measured-margin")) : 0.8;
        if (!(margin > 0 && margin <= 1)) throw InputError("--measured-margin", "must be in (0, 1]");
        req.vehicle = measured_vehicle(cached_capability(cache), margin, a.flag("rough-climb"));
      }
      if (auto v = a.get("tracking-margin")) {
        if (!req.vehicle) req.vehicle = VehicleModel{};
        req.vehicle->tracking_margin = cli::parse_double("--tracking-margin", *v);
        if (!(req.vehicle->tracking_margin >= 0)) throw InputError("--tracking-margin", "must be >= 0 (m)");
      }
      if (auto v = a.get("drift-margin")) {
        if (!req.vehicle) req.vehicle = VehicleModel{};
        req.vehicle->drift_margin = cli::parse_double("--drift-margin", *v);
        if (!(req.vehicle->drift_margin >= 0)) throw InputError("--drift-margin", "must be >= 0 (m)");
      }
      if (auto v = a.get("slide-per-roll")) {
        if (!req.vehicle) req.vehicle = VehicleModel{};
        const double slide = cli::parse_double("--slide-per-roll", *v);
        TrialRequest::validate_vehicle_field(&VehicleModel::slide_per_roll, slide, "--slide-per-roll");
        req.vehicle->slide_per_roll = slide;
      }
      if (auto v = a.get("ta-cost-limit")) {
        if (!req.vehicle) req.vehicle = VehicleModel{};
        req.vehicle->ta_cost_limit = cli::parse_double("--ta-cost-limit", *v);
        if (!(req.vehicle->ta_cost_limit >= 0 && req.vehicle->ta_cost_limit <= 1))
          throw InputError("--ta-cost-limit", "must be in [0, 1] (0: off)");
      }
    }
    if (cmd != "drive")
      for (const char* o : {"paths-file", "on-map", "speed-scale"})
        if (a.get(o) || a.flag(o)) throw InputError(std::string("--") + o, "only the drive command takes it");
    std::vector<NamedPath> given;  // drive: read before the world is made (a scan takes a while)
    PathDriveOptions replay;
    if (cmd == "drive") {
      replay.on_map = a.flag("on-map");
      replay.json = a.flag("json");
      replay.trajectory = a.flag("trajectory");
      if (auto v = a.get("dry-run-hole-fill")) {
        replay.fill = parse_hole_fill(*v, "--dry-run-hole-fill");
        if (!replay.on_map) throw InputError("--dry-run-hole-fill", "needs --on-map (it fills the map's heightmap)");
      }
      if (replay.trajectory && !replay.json) throw InputError("--trajectory", "needs --json (it is a field of the JSON record)");
      if (auto v = a.get("dry-run-sharpen")) {
        replay.sharpen = cli::parse_double("--dry-run-sharpen", *v);
        TrialRequest::validate_sharpen(replay.sharpen, "--dry-run-sharpen");
        if (!replay.on_map) throw InputError("--dry-run-sharpen", "needs --on-map (it sharpens the map's heightmap)");
      }
      replay.recoveries = recoveries;
      if (auto v = a.get("speed-scale")) validate_speed_scale(replay.speed_scale = cli::parse_double("--speed-scale", *v));
      const std::string file = a.require("paths-file");
      given = read_paths_json(cli::read_file(file, "--paths-file"), file);
    }
    const World world = make_world(spec, cache, progress, {true, cmd != "map" && cmd != "drive"});
    if (cmd == "map") {
      const auto cls = classify(world.terrain);
      double f[3] = {0, 0, 0};
      for (TerrainClass c : cls) f[static_cast<int>(c)] += 1.0 / cls.size();
      const auto [lo, hi] = std::minmax_element(world.terrain.z.begin(), world.terrain.z.end());
      std::printf("terrain %s: %.0f x %.0f m at %.2f m, relief %.2f m, classes low %.2f semi %.2f high %.2f, "
                  "estimated D %.3f\nmap %s\nchecksum %s\n",
                  world.label.c_str(), world.terrain.width(), world.terrain.depth(), world.terrain.resolution, *hi - *lo,
                  f[0], f[1], f[2], estimate_fractal_dimension(world.terrain, 0.6, 6.0), world.map_path.c_str(),
                  world.map_checksum.c_str());
      if (auto out = a.get("out")) {
        std::ifstream in(world.map_path, std::ios::binary);
        std::ofstream o(*out, std::ios::binary);
        o << in.rdbuf();
        if (!o) throw InputError("--out", "cannot write " + *out);
      }
      if (auto out = a.get("truth-out")) {
        PointList truth;
        truth.reserve(world.terrain.z.size());
        for (int j = 0; j < world.terrain.ny; ++j)
          for (int i = 0; i < world.terrain.nx; ++i)
            truth.emplace_back(static_cast<float>(world.terrain.x(i)), static_cast<float>(world.terrain.y(j)), world.terrain.at(i, j));
        try {
          save_point_cloud(*out, truth);
        } catch (const InputError& e) {
          throw InputError("--truth-out", e.what());
        }
        progress("wrote the ground truth (" + std::to_string(truth.size()) + " points) to " + *out);
      }
      return 0;
    }
    if (cmd == "picture") {
      Overlay overlay;
      if (auto t = a.get("trial")) {
        const std::string json = cli::read_file(*t, "--trial");
        overlay.planned = read_path(json, "planned");
        overlay.driven = read_path(json, "trajectory");
      }
      overlay.title = world.label;
      if (a.flag("ta") || a.get("ta-vehicle")) {  // TA's verdicts on the lidar map, worst over 8 headings
        const VehicleProfile profile = cli::vehicle_profile_arg(a.get("ta-vehicle").value_or(std::string(kDefaultVehicleProfile)));
        const TerrainAssessor ta(world.map, profile.vehicle);
        RegionSpec spec;
        const Bounds& b = world.map->bounds();
        spec.min_x = b.min.x(), spec.min_y = b.min.y(), spec.max_x = b.max.x(), spec.max_y = b.max.y();
        spec.resolution = cli::parse_positive("--ta-resolution", a.get("ta-resolution").value_or("0.5"), "m");
        spec.headings = evenly_spaced_headings(8, "headings");
        spec.worst = true;
        progress("assessing the map for " + profile.name + " (worst over 8 headings)...");
        overlay.ta = assess_region(ta, spec);
        overlay.title += " TA: " + profile.name;
      }
      const std::string out = a.require("out");
      write_terrain_png(out, world.terrain, world.missions, overlay);
      progress("wrote " + out);
      return 0;
    }
    if (cmd == "trial") {
      PlanningClient client(a.get("server").value_or(env_server ? env_server : "127.0.0.1:50051"),
                            a.get("token").value_or(env_token ? env_token : ""));
      const std::string map_id = req.straight_line ? "" : client.ensure_map(world);
      const TrialRecord r = run_trial(client, world, map_id, mission, req);
      const std::string json = trial_json(r, a.flag("paths"));
      if (auto out = a.get("out")) {
        std::ofstream o(*out);
        o << json;
        if (!o) throw InputError("--out", "cannot write " + *out);
      }
      if (a.flag("json")) {
        std::cout << json;
      } else {
        std::printf("trial       %s M%d, %s, seed %llu (map %s)\n", world.label.c_str(), r.mission, r.preset.c_str(),
                    static_cast<unsigned long long>(r.seed), r.map_checksum.c_str());
        std::printf("outcome     %s%s%s\n", r.outcome.c_str(), r.failure_reason.empty() ? "" : ": ", r.failure_reason.c_str());
        if (!req.straight_line)
          std::printf("plan        %s in %.1f ms (PT), planned length %.2f m%s\n", r.plan_outcome.c_str(), r.pt_ms, r.planned_length,
                      r.at_capability ? ", at the vehicle's capability (no path within its limits)" : "");
        if (r.dry_runs_passed >= 0)
          std::printf("dry runs    plan %d of %d driven, passed %d of %d dry runs on the map (%.0f ms)\n", r.driven_plan, r.plans,
                      r.dry_runs_passed, req.dry_runs(), r.dry_run_wall_ms);
        if (r.live_updates > 0)
          std::printf("live map    %d scans sent as updates (the copy at version %llu, %.0f ms in all), %d plans on them, %d "
                      "driven\n",
                      r.live_updates, static_cast<unsigned long long>(r.live_map_version), r.live_update_ms, r.live_replans,
                      r.live_replans_driven);
        if (r.outcome != "plan_failed")
          std::printf("drive       TPL %.2f m, excess %.2f m over %.1f m straight and %.2f m over the %.1f m reference path, "
                      "%.1f s simulated in %.0f ms\n",
                      r.tpl, r.excess, r.distance, r.excess_over_reference, r.reference_length, r.drive_time_s, r.drive_wall_ms);
      }
      return r.outcome == "success" ? 0 : 1;
    }
    if (cmd == "drive") return drive_paths(world, given, replay);
    throw InputError("command", "unknown command '" + cmd + "' (map, missions, trial, picture, drive, campaign, merge)");
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-sim: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-sim: error: %s\n", e.what());
    return 3;
  }
}
