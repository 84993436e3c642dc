#include "campaign.hpp"

#include "capability.hpp"

#include <fcntl.h>
#include <google/protobuf/util/json_util.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "muons/error.hpp"
#include "muons/hash.hpp"
#include "muons/planner.hpp"
#include "muons/random.hpp"
#include "muons/sim/v1/campaign.pb.h"
#include "trial.hpp"
#include "trial_claims.hpp"
#include "world.hpp"

namespace muons::sim {
namespace {

// A campaign's trials are listed up front: far more than any night's work is a mistake.
constexpr std::size_t kMaxCampaignTrials = 10'000'000;

uint64_t mix(uint64_t x) {  // splitmix64 finalizer
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    if (c != '\n') out += c;
  }
  return out + "\"";
}

// Splits one CSV line (quoted fields allowed).
std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

std::string num(double v, int prec = 6) {
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", prec, v);
  return b;
}

std::size_t header_fields() { return csv_split(results_header()).size(); }

// Keys of the complete rows of an existing results file; cuts a torn last row when asked
// (not by parallel workers, whose siblings may be appending).
std::set<std::string> finished_keys(const std::string& path, bool cut_torn = true) {
  std::set<std::string> keys;
  std::ifstream in(path, std::ios::binary);
  if (!in) return keys;
  const std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  std::size_t good_end = 0, pos = 0;
  bool first = true;
  while (pos < all.size()) {
    const std::size_t nl = all.find('\n', pos);
    if (nl == std::string::npos) break;  // a torn row: no newline
    const std::string line = all.substr(pos, nl - pos);
    if (first) {
      if (line + "\n" != results_header())
        throw InputError(path, "is not a results file of this version (its header differs); use another --results");
      first = false;
    } else {
      const auto f = csv_split(line);
      if (f.size() != header_fields()) break;
      keys.insert(f[0]);
    }
    good_end = nl + 1;
    pos = nl + 1;
  }
  if (cut_torn && good_end < all.size() && truncate(path.c_str(), static_cast<off_t>(good_end)) != 0)
    throw std::runtime_error("cannot cut the torn last row of " + path);
  return keys;
}

}  // namespace

ResultsTally tally_results(const std::string& path) {
  ResultsTally t;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return t;  // the header
  const std::vector<std::string> names = csv_split(results_header().substr(0, results_header().size() - 1));
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
  };
  const std::size_t straight = column("straight_line"), outcome = column("outcome");
  while (std::getline(in, line)) {
    const auto f = csv_split(line);
    if (f.size() != names.size()) continue;  // a torn last row
    ++t.rows;
    const bool ok = f[outcome] == "success";
    if (f[straight] == "1") ++t.straight, t.straight_ok += ok;
    else ++t.planned, t.planned_ok += ok;
  }
  return t;
}

std::string ResultsTally::line() const {
  const auto sr = [](std::size_t ok, std::size_t n) { return n ? static_cast<double>(ok) / n : 0.0; };
  char b[160];
  std::snprintf(b, sizeof b, "SR %.3f of %zu planned, straight line %.3f of %zu", sr(planned_ok, planned), planned,
                sr(straight_ok, straight), straight);
  return b;
}

const std::string& results_header() {
  static const std::string h =
      "key,campaign,terrain,mission,set,repetition,seed,r_exp_birrt,k,r_exp_rrtstar,alpha,n_max_avg,delta_max,delta_min,"
      "straight_line,distance_m,plan_outcome,pt_ms,planned_length_m,outcome,failure_reason,tpl_m,excess_m,"
      "drive_time_s,plan_wall_ms,drive_wall_ms,max_cross_track_m,fail_x,fail_y,fail_ta_reason,fail_roll,fail_pitch,"
      "fail_roughness,fail_cross_track_m,fail_in_corridor,plans,driven_plan,dry_runs_passed,dry_run_wall_ms,terrain_seed,"
      "map_checksum,reference_length_m,excess_over_reference_m,start_forgiven,planned_mean_ta_cost,planned_max_ta_cost,at_capability,"
      "live_updates,live_replans,live_replans_driven,live_update_ms,driven_cautious,recoveries\n";
  return h;
}

std::vector<PlannerParameters> sample_parameter_sets(int count, uint64_t seed) {
  Rng rng(seed);
  const auto positive_gauss = [&](double mu, double sigma, double hi) {
    for (;;) {
      const double v = mu + sigma * rng.gaussian();
      if (v > 0 && v <= hi) return v;
    }
  };
  std::vector<PlannerParameters> out;
  for (int i = 0; i < count; ++i) {
    PlannerParameters p;
    p.r_exp_birrt = rng.uniform(0.03, 3.0);
    p.k = positive_gauss(0.1, 0.1, 1e9);
    p.r_exp_rrtstar = positive_gauss(0.1, 0.1, 1e9);
    p.alpha = positive_gauss(0.25, 0.25, 1.0);
    p.n_max_avg = rng.uniform(5, 100);
    do {
      p.delta_max = rng.uniform(0.01, 1.0);
      p.delta_min = rng.uniform(0.001, 0.1);
    } while (p.delta_min > p.delta_max);
    out.push_back(p);
  }
  return out;
}

CampaignPlan parse_campaign(const std::string& json, const std::string& source) {
  v1::Campaign c;
  google::protobuf::util::JsonParseOptions opt;
  const auto st = google::protobuf::util::JsonStringToMessage(json, &c, opt);
  if (!st.ok()) throw InputError(source, "not a valid campaign: " + std::string(st.message()));
  CampaignPlan plan;
  plan.name = c.name().empty() ? "campaign" : c.name();
  plan.server = c.server();
  if (c.terrain_size() < 0) throw InputError("terrain_size", "must be > 0");
  if (c.terrain_size() > 0) plan.terrain_size = c.terrain_size();
  if (c.mission_distance() < 0) throw InputError("mission_distance", "must be > 0");
  if (c.mission_distance() > 0) plan.mission_distance = c.mission_distance();
  PlanOptions::validate_time_budget(c.time_budget_s(), "time_budget_s");
  plan.time_budget_s = c.time_budget_s();
  if (!(c.goal_tolerance_m() >= 0) || !std::isfinite(c.goal_tolerance_m()))
    throw InputError("goal_tolerance_m", "must be a finite number >= 0 (m)");
  plan.goal_tolerance_m = c.goal_tolerance_m();
  plan.partial_extensions = c.partial_extensions();
  if (c.birrt_max_iterations() < 0 || c.birrt_max_iterations() > PlanOptions::kMaxBirrtIterations)
    throw InputError("birrt_max_iterations", "must be in [0, " + std::to_string(PlanOptions::kMaxBirrtIterations) + "] (0: the planner's default)");
  plan.birrt_max_iterations = c.birrt_max_iterations();
  if (c.has_birrt_focus_iterations()) {
    PlanOptions::validate_focus_iterations(c.birrt_focus_iterations(), "birrt_focus_iterations");
    plan.birrt_focus_iterations = c.birrt_focus_iterations();
  }
  if (!std::isfinite(c.tracking_margin_m()) || c.tracking_margin_m() < 0 || c.tracking_margin_m() > 10)
    throw InputError("tracking_margin_m", "must be a finite number in [0, 10] (m)");
  plan.tracking_margin_m = c.tracking_margin_m();
  if (!std::isfinite(c.drift_margin_m()) || c.drift_margin_m() < 0 || c.drift_margin_m() > 10)
    throw InputError("drift_margin_m", "must be a finite number in [0, 10] (m)");
  plan.drift_margin_m = c.drift_margin_m();
  {
    VehicleModel check;  // the vehicle's own bounds and message
    check.ta_cost_limit = c.ta_cost_limit();
    try {
      check.validate();
    } catch (const InputError&) {
      throw InputError("ta_cost_limit", "must be in [0, 1] (the mean of roll, pitch and roughness over their limits; 0: off)");
    }
    plan.ta_cost_limit = c.ta_cost_limit();
  }
  TrialRequest::validate_vehicle_field(&VehicleModel::slide_per_roll, c.slide_per_roll(), "slide_per_roll");
  plan.slide_per_roll = c.slide_per_roll();
  plan.allow_untraversable_start = c.allow_untraversable_start();
  if (c.no_capability_search() && c.server_profile().empty())
    throw InputError("no_capability_search", "needs server_profile (the campaign's own vehicles have no capability to search at)");
  plan.no_capability_search = c.no_capability_search();
  PlanOptions::validate_refine_time(c.refine_time_s(), "refine_time_s");
  plan.refine_time_s = c.refine_time_s();
  PlanOptions::validate_refine_evaluations(c.refine_evaluations(), "refine_evaluations");
  plan.refine_evaluations = c.refine_evaluations();
  PlanOptions::validate_turn_weight(c.w_turn(), "w_turn");
  plan.w_turn = c.w_turn();
  PlanOptions::validate_terrain_weight(c.w_terrain(), "w_terrain");
  plan.w_terrain = c.w_terrain();
  TrialRequest::validate_dry_run_plans(c.dry_run_plans(), "dry_run_plans");
  plan.dry_run_plans = c.dry_run_plans();
  TrialRequest::validate_weak_friction(c.dry_run_weak_friction(), "dry_run_weak_friction");
  TrialRequest::require_dry_runs(c.dry_run_weak_friction() != 0, c.dry_run_plans(), "dry_run_weak_friction",
                                 "dry_run_plans");
  plan.dry_run_weak_friction = c.dry_run_weak_friction();
  plan.dry_run_start_offsets.assign(c.dry_run_start_offsets().begin(), c.dry_run_start_offsets().end());
  TrialRequest::validate_start_offsets(plan.dry_run_start_offsets, "dry_run_start_offsets");
  TrialRequest::require_dry_runs(!plan.dry_run_start_offsets.empty(), c.dry_run_plans(), "dry_run_start_offsets",
                                 "dry_run_plans");
  TrialRequest{}.validate_min_progress(c.dry_run_min_progress_m(), "dry_run_min_progress_m");
  TrialRequest::require_dry_runs(c.dry_run_min_progress_m() != 0, c.dry_run_plans(), "dry_run_min_progress_m",
                                 "dry_run_plans");
  plan.dry_run_min_progress = c.dry_run_min_progress_m();
  TrialRequest::validate_sharpen(c.dry_run_sharpen(), "dry_run_sharpen");
  TrialRequest::require_dry_runs(c.dry_run_sharpen() != 0, c.dry_run_plans(), "dry_run_sharpen", "dry_run_plans");
  plan.dry_run_sharpen = c.dry_run_sharpen();
  TrialRequest::validate_keep_out(c.dry_run_keep_out_m(), "dry_run_keep_out_m");
  TrialRequest::require_dry_runs(c.dry_run_keep_out_m() != 0, c.dry_run_plans(), "dry_run_keep_out_m", "dry_run_plans");
  plan.dry_run_keep_out = c.dry_run_keep_out_m();
  TrialRequest::require_dry_runs(c.dry_run_every_drive(), c.dry_run_plans(), "dry_run_every_drive", "dry_run_plans");
  plan.dry_run_every_drive = c.dry_run_every_drive();
  TrialRequest::validate_cautious_margin(c.dry_run_cautious_margin(), "dry_run_cautious_margin");
  TrialRequest::require_dry_runs(c.dry_run_cautious_margin() != 0, c.dry_run_plans(), "dry_run_cautious_margin",
                                 "dry_run_plans");
  plan.dry_run_cautious_margin = c.dry_run_cautious_margin();
  if (!c.dry_run_hole_fill().empty()) plan.dry_run_hole_fill = parse_hole_fill(c.dry_run_hole_fill(), "dry_run_hole_fill");
  TrialRequest::require_dry_runs(plan.dry_run_hole_fill != HoleFill::Mean, c.dry_run_plans(), "dry_run_hole_fill",
                                 "dry_run_plans");
  TrialRequest::validate_live_scan_every(c.live_scan_every_m(), "live_scan_every_m");
  plan.live_scan_every = c.live_scan_every_m();
  validate_recoveries(c.drive_recoveries(), "drive_recoveries");
  plan.drive_recoveries = c.drive_recoveries();
  if (!c.server_profile().empty()) {
    for (const auto& [set, name] : {std::pair{!c.vehicle_profile().empty(), "vehicle_profile"},
                                    {c.measured_margin() != 0, "measured_margin"}, {c.rough_climb(), "rough_climb"},
                                    {c.tracking_margin_m() != 0, "tracking_margin_m"}, {c.drift_margin_m() != 0, "drift_margin_m"}})
      if (set)
        throw InputError(name, std::string("with server_profile the vehicle is the server's profile \"") +
                                   c.server_profile() + "\": leave " + name + " out");
    plan.server_profile = c.server_profile();
  }
  if (!c.vehicle_profile().empty()) plan.vehicle_profile = c.vehicle_profile();
  if (plan.vehicle_profile != "paper" && plan.vehicle_profile != "measured")
    throw InputError("vehicle_profile", "must be \"paper\" or \"measured\", got \"" + plan.vehicle_profile + "\"");
  if (c.measured_margin() != 0) {
    if (!std::isfinite(c.measured_margin()) || c.measured_margin() < 0 || c.measured_margin() > 1)
      throw InputError("measured_margin", "must be in (0, 1] (0: the default 0.8)");
    if (plan.vehicle_profile != "measured") throw InputError("measured_margin", "needs vehicle_profile \"measured\"");
    plan.measured_margin = c.measured_margin();
  }
  if (c.rough_climb() && plan.vehicle_profile != "measured") throw InputError("rough_climb", "needs vehicle_profile \"measured\"");
  plan.rough_climb = c.rough_climb();
  if (c.terrains().empty()) throw InputError("terrains", "name at least one terrain (T1, T2, T3)");
  if (!c.terrain_seeds().empty()) {
    plan.terrain_seeds.assign(c.terrain_seeds().begin(), c.terrain_seeds().end());
    if (std::set<uint64_t>(plan.terrain_seeds.begin(), plan.terrain_seeds.end()).size() != plan.terrain_seeds.size())
      throw InputError("terrain_seeds", "names a seed twice");
  }
  if (!std::isfinite(c.mission_separation_m()) || c.mission_separation_m() < 0)
    throw InputError("mission_separation_m", "must be a finite number >= 0 (m; 0: a tenth of the terrain's side, at most 10 m)");
  plan.mission_separation_m = c.mission_separation_m();
  plan.mission_seed = c.mission_seed();
  if (!c.split().empty() && c.split() != "train" && c.split() != "test")
    throw InputError("split", "must be \"train\" or \"test\", got \"" + c.split() + "\"");
  plan.split = c.split();
  for (double g : c.terrain_g_scales())
    if (!(g > 0 && g <= 10)) throw InputError("terrain_g_scales", "each must be a number in (0, 10]");
  plan.terrain_g_scales.assign(c.terrain_g_scales().begin(), c.terrain_g_scales().end());
  if (!(c.terrain_mask_sharpness() >= 0 && c.terrain_mask_sharpness() <= 50))
    throw InputError("terrain_mask_sharpness", "must be in [0, 50] (0: the presets' own)");
  plan.terrain_mask_sharpness = c.terrain_mask_sharpness();
  if (!(std::abs(c.terrain_mask_offset()) <= 3)) throw InputError("terrain_mask_offset", "must be in [-3, 3] (standard deviations)");
  plan.terrain_mask_offset = c.terrain_mask_offset();
  if (!(c.terrain_mask_scale() == 0 || (c.terrain_mask_scale() >= 0.05 && c.terrain_mask_scale() <= 1)))
    throw InputError("terrain_mask_scale", "must be in [0.05, 1] (0: the presets' own, 1)");
  plan.terrain_mask_scale = c.terrain_mask_scale();
  for (const auto& t : c.terrains())
    if (plan.terrain_g_scales.size() > 1 && plan.terrain_g_scales.size() != terrain_preset(t).layers.size())
      throw InputError("terrain_g_scales", "gives " + std::to_string(plan.terrain_g_scales.size()) + " scales for the " +
                                               std::to_string(terrain_preset(t).layers.size()) + " layers of " + t);
  for (const auto& t : c.terrains()) plan.terrains.push_back(terrain_preset(t).name);  // validates
  if (c.missions_per_terrain() < 0 || c.missions_per_terrain() > 10000)
    throw InputError("missions_per_terrain", "must be in [1, 10000]");
  if (c.baseline_missions() < 0 || c.baseline_missions() > 10000) throw InputError("baseline_missions", "must be in [1, 10000]");
  if (c.baseline_missions() > 0 && !c.straight_line_baseline())
    throw InputError("baseline_missions", "needs straight_line_baseline: true");
  std::vector<int> missions(c.missions().begin(), c.missions().end());
  const int per_terrain = c.missions_per_terrain() > 0 ? c.missions_per_terrain() : 5;
  if (missions.empty())
    for (int m = 1; m <= per_terrain; ++m) missions.push_back(m);
  for (int m : missions)
    if (m < 1 || m > per_terrain)
      throw InputError("missions", "must be in 1.." + std::to_string(per_terrain) + " (missions_per_terrain), got " +
                                       std::to_string(m));
  std::vector<int> baseline_missions = missions;
  if (c.baseline_missions() > 0) {
    baseline_missions.clear();
    for (int m = 1; m <= c.baseline_missions(); ++m) baseline_missions.push_back(m);
  }
  plan.missions_per_terrain = std::max(per_terrain, c.baseline_missions());
  std::vector<int> all_missions = missions;
  all_missions.insert(all_missions.end(), baseline_missions.begin(), baseline_missions.end());
  if (c.repetitions() < 1 || c.repetitions() > 10000) throw InputError("repetitions", "must be in [1, 10000]");
  for (int i = 0; i < c.parameter_sets_size(); ++i) {
    const auto& ref = c.parameter_sets(i);
    CampaignSet s;
    if (ref.has_values()) {
      const auto& v = ref.values();
      s.values = {v.r_exp_birrt(), v.k(), v.r_exp_rrtstar(), v.alpha(), v.n_max_avg(), v.delta_max(), v.delta_min()};
      try {
        s.values.validate();
      } catch (const InputError& e) {
        throw InputError("parameter_sets[" + std::to_string(i) + "].values." + e.field(),
                         std::string(e.what()).substr(e.field().size() + 2));
      }
      s.name = ref.name().empty() ? "custom" + std::to_string(i + 1) : ref.name();
    } else {
      auto p = find_parameter_set(ref.preset());
      if (!p) throw InputError("parameter_sets[" + std::to_string(i) + "].preset", "unknown parameter set '" + ref.preset() + "'");
      s.preset = ref.preset();
      s.values = *p;
      s.name = ref.name().empty() ? ref.preset() : ref.name();
    }
    plan.sets.push_back(s);
  }
  if (c.sampled().count() < 0 || c.sampled().count() > 10000) throw InputError("sampled.count", "must be in [0, 10000]");
  const auto drawn = sample_parameter_sets(c.sampled().count(), c.sampled().seed());
  for (std::size_t i = 0; i < drawn.size(); ++i) plan.sets.push_back({"S" + std::to_string(i + 1), "", drawn[i], false});
  if (plan.sets.empty() && !c.straight_line_baseline())
    throw InputError("parameter_sets", "name at least one parameter set, sample some, or ask for the baseline");
  std::set<std::string> names;
  for (const auto& s : plan.sets)
    if (!names.insert(s.name).second) throw InputError("parameter_sets", "the name '" + s.name + "' is used twice");
  const int planned_sets = static_cast<int>(plan.sets.size());
  if (c.sets_per_mission() < 0 || c.sets_per_mission() > planned_sets)
    throw InputError("sets_per_mission", "must be in [0, " + std::to_string(planned_sets) + "] (the campaign's sets; 0: all)");
  plan.sets_per_mission = c.sets_per_mission();
  if (c.straight_line_baseline()) plan.sets.push_back({"straight-line", "", {}, true});
  // Counted before they are listed (in double: the product may not fit an int).
  const int sets_each = plan.sets_per_mission > 0 ? plan.sets_per_mission : planned_sets;
  const double per_surface = static_cast<double>(missions.size()) * sets_each * c.repetitions() +
                             (c.straight_line_baseline() ? baseline_missions.size() : 0);
  if (per_surface * plan.terrains.size() * plan.terrain_seeds.size() > kMaxCampaignTrials)
    throw InputError("campaign", "more than " + std::to_string(kMaxCampaignTrials) +
                                     " trials (terrains x terrain_seeds x missions x sets x repetitions)");

  for (const auto& t : plan.terrains)
    for (uint64_t ts : plan.terrain_seeds)
    for (int m : std::set<int>(all_missions.begin(), all_missions.end()))
      for (int s = 0; s < static_cast<int>(plan.sets.size()); ++s) {
        const bool baseline = s >= planned_sets;
        if (!std::count(baseline ? baseline_missions.begin() : missions.begin(),
                        baseline ? baseline_missions.end() : missions.end(), m))
          continue;
        // k of the n sets per mission, in rotation: mission m runs sets (m - 1) k .. (m - 1) k + k - 1 mod n.
        const int k = plan.sets_per_mission, n = planned_sets;
        if (!baseline && k > 0 && ((s - (m - 1) * k) % n + n) % n >= k) continue;
        const int reps = baseline ? 1 : c.repetitions();  // the baseline is deterministic
        for (int r = 1; r <= reps; ++r) {
          CampaignTrial tr;
          tr.terrain = t;
          tr.terrain_seed = ts;
          tr.mission = m;
          tr.set = s;
          tr.repetition = r;
          tr.key = terrain_label(t, ts) + "/M" + std::to_string(m) + "/" + plan.sets[s].name + "/r" + std::to_string(r);
          tr.seed = mix(fnv1a64(tr.key) ^ c.seed()) >> 1;  // fits an int64 column
          plan.trials.push_back(tr);
        }
      }
  return plan;
}

CampaignPlan load_campaign(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot read the campaign file");
  return parse_campaign(std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()), path);
}

// Creates the results file with its header if it does not exist or is empty.
void ensure_results_file(const std::string& path) {
  const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path, "cannot open the results file for appending");
  const bool empty = lseek(fd, 0, SEEK_END) == 0;
  const bool ok = !empty || (write(fd, results_header().data(), results_header().size()) ==
                             static_cast<ssize_t>(results_header().size()) && fsync(fd) == 0);
  close(fd);
  if (!ok) throw std::runtime_error("cannot write " + path);
}

WorldSpec campaign_world(const CampaignPlan& plan, const std::string& t, uint64_t terrain_seed) {
  WorldSpec spec = world_preset(t, plan.terrain_size, plan.mission_distance, terrain_seed);
  spec.missions.count = plan.missions_per_terrain;
  if (plan.mission_separation_m > 0) spec.missions.min_separation = plan.mission_separation_m;
  const std::vector<double>& g = plan.terrain_g_scales;  // one, or one per layer (parse_campaign checked)
  for (std::size_t i = 0; i < spec.terrain.layers.size() && !g.empty(); ++i) spec.terrain.layers[i].G *= g[g.size() > 1 ? i : 0];
  if (plan.terrain_mask_sharpness > 0) spec.terrain.mask_sharpness = plan.terrain_mask_sharpness;
  spec.terrain.mask_offset += plan.terrain_mask_offset;
  if (plan.terrain_mask_scale > 0) spec.terrain.mask_scale = plan.terrain_mask_scale;
  if (plan.mission_seed) spec.missions.seed = fnv1a64(std::to_string(plan.mission_seed) + "/" + std::to_string(spec.terrain.seed));
  return spec;
}

// A campaign that only drives straight lines plans nothing: its worlds need no lidar map.
WorldParts campaign_parts(const CampaignPlan& plan) {
  const bool plans = std::any_of(plan.sets.begin(), plan.sets.end(), [](const CampaignSet& s) { return !s.straight_line; });
  return {plans, true};
}

void prepare_campaign(const CampaignPlan& plan, const CampaignRun& run) {
  ensure_results_file(run.results);
  finished_keys(run.results);  // checks the header and cuts a torn last row before workers start
  const std::string server = run.server.empty() ? (plan.server.empty() ? "127.0.0.1:50051" : plan.server) : run.server;
  PlanningClient client(server, run.token);
  for (const auto& t : plan.terrains)
    for (uint64_t ts : plan.terrain_seeds) {
      const World w = make_world(campaign_world(plan, t, ts), run.cache_dir,
                                 [](const std::string& l) { std::fprintf(stderr, "muons-sim: %s\n", l.c_str()); },
                                 campaign_parts(plan));
      if (w.map) client.ensure_map(w);
    }
}

CampaignSummary run_campaign(const CampaignPlan& plan, const CampaignRun& run) {
  if (run.shards < 1 || run.shard < 0 || run.shard >= run.shards) throw InputError("--shard", "must be i/N with 0 <= i < N");
  const auto t0 = std::chrono::steady_clock::now();
  CampaignSummary sum;
  std::vector<bool> to_run(plan.trials.size(), false);
  std::size_t to_run_count = 0;
  std::set<std::string> needed;  // the worlds of the trials left to run
  ensure_results_file(run.results);
  const std::set<std::string> done = finished_keys(run.results, !run.worker);
  for (std::size_t k = 0; k < plan.trials.size(); ++k) {
    if (static_cast<int>(k % run.shards) != run.shard) continue;
    ++sum.in_shard;
    if (done.count(plan.trials[k].key)) {
      ++sum.already_done;
    } else {
      to_run[k] = true;
      ++to_run_count;
      needed.insert(terrain_label(plan.trials[k].terrain, plan.trials[k].terrain_seed));
    }
  }
  // Trial indices in order, or, for one of several workers, from their shared counter (each
  // index to one worker, so a trial another worker finished since this one read the results
  // is never handed out twice).
  std::optional<TrialClaims> claims;
  if (!run.claims.empty()) claims.emplace(run.claims);
  std::size_t serial = 0;
  const auto next_index = [&] { return claims ? claims->next() : serial++; };
  const auto next_trial = [&]() -> const CampaignTrial* {
    for (std::size_t k = next_index(); k < plan.trials.size(); k = next_index())
      if (to_run[k]) return &plan.trials[k];
    return nullptr;
  };
  const int fd = open(run.results.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) throw InputError(run.results, "cannot open the results file for appending");
  // Planned paths (for the waypoint heatmaps), one JSON line per trial beside the results.
  const std::string paths = run.results + ".paths.jsonl";
  const int pfd = open(paths.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (pfd < 0) throw InputError(paths, "cannot open the paths file for appending");
  // Worlds (terrain, missions, map) once per terrain, before the workers start.
  std::map<std::string, World> worlds;
  // Only the worlds this shard's trials need.
  for (const auto& t : plan.terrains)
    for (uint64_t ts : plan.terrain_seeds)
      if (needed.count(terrain_label(t, ts)))
        worlds.emplace(terrain_label(t, ts), make_world(
                                               campaign_world(plan, t, ts), run.cache_dir,
                                               [](const std::string& l) { std::fprintf(stderr, "muons-sim: %s\n", l.c_str()); },
                                               campaign_parts(plan)));
  const std::string server = run.server.empty() ? (plan.server.empty() ? "127.0.0.1:50051" : plan.server) : run.server;
  std::map<std::string, std::string> map_ids;
  {
    PlanningClient client(server, run.token);
    for (auto& [t, w] : worlds)
      if (w.map) map_ids[t] = client.ensure_map(w);
  }

  std::optional<VehicleModel> vehicle;  // unset: the planner's defaults, the paper's limits
  if (plan.vehicle_profile == "measured")
    vehicle = measured_vehicle(cached_capability(run.cache_dir), plan.measured_margin, plan.rough_climb);
  if ((plan.tracking_margin_m > 0 || plan.drift_margin_m > 0 || plan.ta_cost_limit > 0 || plan.slide_per_roll > 0) &&
      plan.server_profile.empty()) {
    if (!vehicle) vehicle = VehicleModel{};
    vehicle->tracking_margin = plan.tracking_margin_m;
    vehicle->drift_margin = plan.drift_margin_m;
    vehicle->ta_cost_limit = plan.ta_cost_limit;
    vehicle->slide_per_roll = plan.slide_per_roll;
  }

  std::optional<VehicleModel> cautious;  // the replans' after a failed dry run
  if (plan.dry_run_cautious_margin > 0) cautious = measured_vehicle(cached_capability(run.cache_dir), plan.dry_run_cautious_margin);

  std::size_t finished = 0;
  ResultsTally tally;  // this run's trials, the planned and the straight line apart
  const bool tty = isatty(STDERR_FILENO);
  const auto report = [&](bool last) {
    const std::size_t n = finished, total = to_run_count;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double eta = n ? el / n * (total - n) : 0;
    const int width = 30, bar = total ? static_cast<int>(width * n / total) : width;
    char line[200];
    std::snprintf(line, sizeof line, "[%s%s] %zu/%zu trials  %s  elapsed %dm%02ds  ETA %dm%02ds",
                  std::string(bar, '#').c_str(), std::string(width - bar, '.').c_str(), n, total, tally.line().c_str(),
                  static_cast<int>(el) / 60, static_cast<int>(el) % 60, static_cast<int>(eta) / 60, static_cast<int>(eta) % 60);
    std::fprintf(stderr, tty ? "\r%s%s" : "%s%s", line, (tty && !last) ? "" : "\n");
  };
  PlanningClient client(server, run.token);
  std::exception_ptr failure;
  while (const CampaignTrial* t = next_trial()) {
    const CampaignTrial& tr = *t;
    const CampaignSet& set = plan.sets[tr.set];
    TrialRequest req;
    req.straight_line = set.straight_line;
    if (set.preset.empty()) req.values = set.values;
    else req.preset = set.preset;
    req.seed = tr.seed;
    req.time_budget_s = plan.time_budget_s;
    req.goal_tolerance_m = plan.goal_tolerance_m;
    req.partial_extensions = plan.partial_extensions;
    req.birrt_max_iterations = plan.birrt_max_iterations;
    req.birrt_focus_iterations = plan.birrt_focus_iterations;
    req.refine_time_s = plan.refine_time_s;
    req.refine_evaluations = plan.refine_evaluations;
    req.w_turn = plan.w_turn;
    req.w_terrain = plan.w_terrain;
    req.allow_untraversable_start = plan.allow_untraversable_start;
    req.no_capability_search = plan.no_capability_search;
    req.dry_run_plans = plan.dry_run_plans;
    req.server_profile = plan.server_profile;
    if (plan.dry_run_weak_friction != 0) req.dry_run_weak_friction = plan.dry_run_weak_friction;
    req.dry_run_start_offsets = plan.dry_run_start_offsets;
    req.dry_run_min_progress = plan.dry_run_min_progress;
    req.dry_run_sharpen = plan.dry_run_sharpen;
    req.dry_run_every_drive = plan.dry_run_every_drive;
    req.dry_run_cautious_vehicle = cautious;
    req.dry_run_hole_fill = plan.dry_run_hole_fill;
    req.dry_run_keep_out = plan.dry_run_keep_out;
    req.live_scan_every = plan.live_scan_every;
    req.drive.recovery.attempts = plan.drive_recoveries;
    req.vehicle = vehicle;
    if (!plan.server_profile.empty() && plan.ta_cost_limit > 0) req.vehicle_fields.emplace_back("ta_cost_limit", plan.ta_cost_limit);
    if (!plan.server_profile.empty() && plan.slide_per_roll > 0) req.vehicle_fields.emplace_back("slide_per_roll", plan.slide_per_roll);
    TrialRecord r;
    try {
      const std::string label = terrain_label(tr.terrain, tr.terrain_seed);
      r = run_trial(client, worlds.at(label), set.straight_line ? "" : map_ids.at(label), tr.mission, req);
    } catch (...) {
      failure = std::current_exception();  // rows written so far stay; a rerun resumes
      break;
    }
    const PlannerParameters& p = set.straight_line ? r.params : set.values;
    std::ostringstream row;
    row << csv_field(tr.key) << "," << csv_field(plan.name) << "," << tr.terrain << "," << tr.mission << ","
        << csv_field(set.name) << "," << tr.repetition << "," << tr.seed << "," << num(p.r_exp_birrt) << "," << num(p.k)
        << "," << num(p.r_exp_rrtstar) << "," << num(p.alpha) << "," << num(p.n_max_avg) << "," << num(p.delta_max)
        << "," << num(p.delta_min) << "," << (set.straight_line ? 1 : 0) << "," << num(r.distance, 8) << ","
        << r.plan_outcome << "," << num(r.pt_ms) << "," << num(r.planned_length, 8) << "," << r.outcome << ","
        << csv_field(r.failure_reason) << "," << num(r.tpl, 8) << "," << num(r.excess, 8) << "," << num(r.drive_time_s)
        << "," << num(r.plan_wall_ms) << "," << num(r.drive_wall_ms) << "," << num(r.max_cross_track);
    const TrialRecord::Forensics& f = r.failure;  // empty fields unless a drive failed
    if (f.set)
      row << "," << num(f.x) << "," << num(f.y) << "," << f.ta_reason << "," << num(f.roll) << "," << num(f.pitch) << ","
          << num(f.roughness) << "," << num(f.cross_track) << "," << (f.in_corridor ? 1 : 0);
    else
      row << ",,,,,,,,";
    row << "," << r.plans << "," << r.driven_plan << ",";
    if (r.dry_runs_passed >= 0) row << r.dry_runs_passed;
    row << "," << num(r.dry_run_wall_ms) << "," << tr.terrain_seed << "," << r.map_checksum << ","
        << num(r.reference_length, 8) << ",";
    if (r.outcome != "plan_failed") row << num(r.excess_over_reference, 8);
    row << "," << (r.start_forgiven ? 1 : 0) << ",";
    if (r.planned_max_ta_cost) row << num(*r.planned_mean_ta_cost) << "," << num(*r.planned_max_ta_cost);
    else row << ",";
    row << "," << (r.at_capability ? 1 : 0) << "," << r.live_updates << "," << r.live_replans << ","
        << r.live_replans_driven << "," << num(r.live_update_ms) << "," << (r.driven_cautious ? 1 : 0) << "," << r.recoveries
        << "\n";
    const std::string line = row.str();
    // One write per row on an O_APPEND descriptor, then fsync: a kill loses at most the
    // trial in flight, and a torn row (no newline) is cut when the campaign resumes.
    if (write(fd, line.data(), line.size()) != static_cast<ssize_t>(line.size()) || fsync(fd) != 0) {
      failure = std::make_exception_ptr(std::runtime_error("cannot append to " + run.results));
      break;
    }
    std::ostringstream pl;
    pl << "{\"key\": \"" << tr.key << "\", \"waypoints\": [";
    // Exact (17 digits): a drive is chaotic, 0.1 mm off a waypoint can turn its outcome, and
    // `muons-sim drive` replays these paths.
    for (std::size_t w = 0; w < r.planned.size(); ++w)
      pl << (w ? ", " : "") << "[" << num(r.planned[w].x(), 17) << ", " << num(r.planned[w].y(), 17) << "]";
    pl << "]}\n";
    const std::string pline = pl.str();
    if (write(pfd, pline.data(), pline.size()) != static_cast<ssize_t>(pline.size())) {
      failure = std::make_exception_ptr(std::runtime_error("cannot append to " + paths));
      break;
    }
    ++finished;
    ++(set.straight_line ? tally.straight : tally.planned);
    (set.straight_line ? tally.straight_ok : tally.planned_ok) += r.outcome == "success";
    if (run.progress && (tty || finished % std::max<std::size_t>(1, to_run_count / 10) == 0 || finished == to_run_count))
      report(finished == to_run_count);
  }
  close(fd);
  close(pfd);
  if (failure) std::rethrow_exception(failure);
  sum.ran = finished;
  sum.succeeded = tally.planned_ok + tally.straight_ok;
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

void merge_results(const std::vector<std::string>& inputs, const std::string& output) {
  std::map<std::string, std::string> rows;  // by key: sorted, each once
  for (const auto& path : inputs) {
    std::ifstream in(path);
    if (!in) throw InputError(path, "cannot read");
    std::string line;
    if (!std::getline(in, line) || line + "\n" != results_header()) throw InputError(path, "is not a muons results file");
    while (std::getline(in, line)) {
      const auto f = csv_split(line);
      if (f.size() != header_fields()) continue;  // a torn last row
      rows.emplace(f[0], line);
    }
  }
  const std::string tmp = output + ".tmp";
  {
    std::ofstream out(tmp);
    out << results_header();
    for (const auto& [k, line] : rows) out << line << "\n";
    if (!out) throw InputError(output, "cannot write");
  }
  if (std::rename(tmp.c_str(), output.c_str()) != 0) throw InputError(output, "cannot move the merged file into place");
  // The planned paths beside each input, each key once.
  std::map<std::string, std::string> paths;
  for (const auto& path : inputs) {
    std::ifstream in(path + ".paths.jsonl");
    for (std::string line; std::getline(in, line);) {
      const auto a = line.find("\"key\": \""), b = line.find('"', a + 8);
      if (a != std::string::npos && b != std::string::npos) paths.emplace(line.substr(a + 8, b - a - 8), line);
    }
  }
  std::ofstream out(output + ".paths.jsonl");
  for (const auto& [k, line] : paths) out << line << "\n";
}

}  // namespace muons::sim
