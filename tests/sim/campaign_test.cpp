#include "campaign.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "muons/error.hpp"

namespace muons::sim {
namespace {

const char* kCampaign = R"({"name": "t", "terrains": ["T1", "T3"], "missions": [1, 2],
  "parameter_sets": [{"preset": "PS3"}, {"values": {"r_exp_birrt": 1, "k": 0.1, "r_exp_rrtstar": 0.1, "alpha": 0.5,
  "n_max_avg": 20, "delta_max": 0.3, "delta_min": 0.03}, "name": "mine"}], "sampled": {"count": 3, "seed": 5},
  "repetitions": 4, "straight_line_baseline": true, "seed": 9})";

TEST(Campaign, ExpandsEveryCombinationWithStableSeeds) {
  const CampaignPlan p = parse_campaign(kCampaign, "test");
  ASSERT_EQ(p.sets.size(), 6u);  // PS3, mine, S1..S3, straight-line
  EXPECT_EQ(p.sets[1].name, "mine");
  EXPECT_EQ(p.sets[2].name, "S1");
  EXPECT_TRUE(p.sets[5].straight_line);
  EXPECT_EQ(p.trials.size(), 2u * 2u * (5u * 4u + 1u));  // the baseline runs once per mission
  std::set<std::string> keys;
  std::set<uint64_t> seeds;
  for (const auto& t : p.trials) {
    keys.insert(t.key);
    seeds.insert(t.seed);
  }
  EXPECT_EQ(keys.size(), p.trials.size());
  EXPECT_EQ(seeds.size(), p.trials.size());
  EXPECT_EQ(p.trials[0].key, "T1/M1/PS3/r1");
  // The same file gives the same seeds; another campaign seed changes them.
  const CampaignPlan again = parse_campaign(kCampaign, "test");
  EXPECT_EQ(again.trials[7].seed, p.trials[7].seed);
  std::string other = kCampaign;
  other.replace(other.find("\"seed\": 9"), 9, "\"seed\": 8");
  EXPECT_NE(parse_campaign(other, "test").trials[7].seed, p.trials[7].seed);
}

TEST(Campaign, SampledSetsFollowThePapersDistributions) {
  const auto sets = sample_parameter_sets(2000, 3);
  double mean_k = 0, mean_bi = 0;
  for (const auto& s : sets) {
    EXPECT_NO_THROW(s.validate());
    EXPECT_GE(s.r_exp_birrt, 0.03);
    EXPECT_LE(s.r_exp_birrt, 3.0);
    EXPECT_GE(s.n_max_avg, 5);
    EXPECT_LE(s.n_max_avg, 100);
    EXPECT_LE(s.delta_min, s.delta_max);
    EXPECT_LE(s.delta_min, 0.1);
    mean_k += s.k / sets.size();
    mean_bi += s.r_exp_birrt / sets.size();
  }
  EXPECT_NEAR(mean_bi, 1.515, 0.06);
  EXPECT_NEAR(mean_k, 0.1 + 0.1 * 0.2876, 0.01);  // N(0.1, 0.1) truncated at 0: mean mu + sigma phi(1)/Phi(1)
  EXPECT_EQ(sample_parameter_sets(5, 3)[4].alpha, sets[4].alpha);
}

TEST(Campaign, BadFilesNameTheField) {
  const auto field = [](const std::string& json) {
    try {
      parse_campaign(json, "c.json");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field(R"({"terrains": ["T1"], "parameter_sets": [{"preset": "PS3"}]})"), "repetitions");
  EXPECT_EQ(field(R"({"terrains": ["T9"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}]})"), "terrain");
  EXPECT_EQ(field(R"({"terrains": ["T1"], "repetitions": 1, "missions": [6], "parameter_sets": [{"preset": "PS3"}]})"), "missions");
  EXPECT_EQ(field(R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS33"}]})"), "parameter_sets[0].preset");
  EXPECT_EQ(field(R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"values": {"alpha": 3}}]})"),
            "parameter_sets[0].values.r_exp_birrt");
  EXPECT_EQ(field(R"({"terrains": ["T1"], "repetitions": 1, "bogus": 1})"), "c.json");
  EXPECT_EQ(field(R"({"terrains": ["T1"], "repetitions": 1})"), "parameter_sets");
  const std::string ok = R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}], )";
  EXPECT_EQ(field(ok + R"("birrt_max_iterations": -1})"), "birrt_max_iterations");
  EXPECT_EQ(field(ok + R"("time_budget_s": 1e12})"), "time_budget_s");  // past the clock's range
  EXPECT_EQ(field(R"({"terrains": ["T1"], "repetitions": 1000000000, "parameter_sets": [{"preset": "PS3"}]})"), "repetitions");
  // 3 terrains x 10,000 missions x 1 set x 400 repetitions: 12 M trials, refused before they are listed.
  EXPECT_EQ(field(R"({"terrains": ["T1", "T2", "T3"], "missions_per_terrain": 10000, "repetitions": 400,
                      "parameter_sets": [{"preset": "PS3"}]})"), "campaign");
  EXPECT_EQ(field(ok + R"("birrt_max_iterations": 2000000})"), "birrt_max_iterations");
  EXPECT_EQ(field(ok + R"("birrt_focus_iterations": -1})"), "birrt_focus_iterations");
  EXPECT_EQ(field(ok + R"("refine_time_s": -0.5})"), "refine_time_s");
  EXPECT_EQ(field(ok + R"("refine_evaluations": -5})"), "refine_evaluations");
  EXPECT_EQ(field(ok + R"("tracking_margin_m": -0.1})"), "tracking_margin_m");
  EXPECT_EQ(field(ok + R"("w_turn": 1000})"), "w_turn");
  EXPECT_EQ(field(ok + R"("w_terrain": -1})"), "w_terrain");
  EXPECT_EQ(field(ok + R"("dry_run_plans": -1})"), "dry_run_plans");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 21})"), "dry_run_plans");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_weak_friction": 1.5})"), "dry_run_weak_friction");
  EXPECT_EQ(field(ok + R"("dry_run_weak_friction": 0.6})"), "dry_run_weak_friction");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_start_offsets": [0.02]})"), "dry_run_start_offsets");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_start_offsets": [0.02, 0.9]})"), "dry_run_start_offsets");
  EXPECT_EQ(field(ok + R"("dry_run_min_progress_m": 1})"), "dry_run_min_progress_m");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_min_progress_m": 3})"), "dry_run_min_progress_m");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_min_progress_m": -0.5})"), "dry_run_min_progress_m");
  EXPECT_EQ(field(ok + R"("dry_run_sharpen": 1})"), "dry_run_sharpen");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_sharpen": 2.5})"), "dry_run_sharpen");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_sharpen": -1})"), "dry_run_sharpen");
  EXPECT_EQ(field(ok + R"("ta_cost_limit": 1.5})"), "ta_cost_limit");
  EXPECT_EQ(field(ok + R"("no_capability_search": true})"), "no_capability_search");  // no server profile
  EXPECT_EQ(field(ok + R"("dry_run_keep_out_m": 1})"), "dry_run_keep_out_m");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_keep_out_m": 6})"), "dry_run_keep_out_m");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_keep_out_m": -1})"), "dry_run_keep_out_m");
  EXPECT_EQ(field(ok + R"("dry_run_every_drive": true})"), "dry_run_every_drive");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_cautious_margin": 0.8})"), "dry_run_cautious_margin");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_hole_fill": "lowest"})"), "dry_run_hole_fill");  // no dry runs
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_hole_fill": "min"})"), "dry_run_hole_fill");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_cautious_margin": 1.5})"), "dry_run_cautious_margin");
  EXPECT_EQ(field(ok + R"("dry_run_plans": 3, "dry_run_cautious_margin": -0.8})"), "dry_run_cautious_margin");
  EXPECT_EQ(field(ok + R"("live_scan_every_m": 0.5})"), "live_scan_every_m");
  EXPECT_EQ(field(ok + R"("drive_recoveries": -1})"), "drive_recoveries");
  EXPECT_EQ(field(ok + R"("drive_recoveries": 11})"), "drive_recoveries");
  EXPECT_EQ(field(ok + R"("live_scan_every_m": -3})"), "live_scan_every_m");
  EXPECT_EQ(field(ok + R"("server_profile": "husky", "measured_margin": 0.9})"), "measured_margin");
  EXPECT_EQ(field(ok + R"("server_profile": "husky", "vehicle_profile": "measured"})"), "vehicle_profile");
  EXPECT_EQ(parse_campaign(ok + R"("server_profile": "husky"})", "c.json").server_profile, "husky");
  EXPECT_EQ(field(ok + R"("terrain_seeds": [1, 2, 1]})"), "terrain_seeds");
  EXPECT_EQ(field(ok + R"("mission_separation_m": -1})"), "mission_separation_m");
  EXPECT_EQ(field(ok + R"("split": "validation"})"), "split");
  EXPECT_EQ(field(ok + R"("sets_per_mission": 2})"), "sets_per_mission");
  EXPECT_EQ(field(ok + R"("terrain_g_scales": [-1]})"), "terrain_g_scales");
  EXPECT_EQ(field(ok + R"("drift_margin_m": -0.1})"), "drift_margin_m");
  EXPECT_EQ(field(ok + R"("slide_per_roll": -1})"), "slide_per_roll");
  EXPECT_EQ(field(ok + R"("slide_per_roll": 25})"), "slide_per_roll");
  EXPECT_EQ(field(ok + R"("terrain_g_scales": [1, 1, 1]})"), "terrain_g_scales");  // the presets have two layers
  EXPECT_EQ(field(ok + R"("terrain_mask_sharpness": -1})"), "terrain_mask_sharpness");
  EXPECT_EQ(field(ok + R"("terrain_mask_sharpness": 60})"), "terrain_mask_sharpness");
  EXPECT_EQ(field(ok + R"("terrain_mask_offset": 4})"), "terrain_mask_offset");
  EXPECT_EQ(field(ok + R"("terrain_mask_scale": 0.01})"), "terrain_mask_scale");
  EXPECT_EQ(field(ok + R"("terrain_mask_scale": 2})"), "terrain_mask_scale");
}

TEST(Campaign, CalibrationScalesMakeTheWorldsTerrain) {
  const std::string base = R"({"terrains": ["T3"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}])";
  const TerrainSpec preset = terrain_preset("T3", 4);
  const WorldSpec plain = campaign_world(parse_campaign(base + "}", "c.json"), "T3", 4);
  EXPECT_EQ(plain.terrain.mask_sharpness, preset.mask_sharpness);
  EXPECT_EQ(plain.terrain.layers[1].G, preset.layers[1].G);
  const WorldSpec scaled = campaign_world(
      parse_campaign(base + R"(, "terrain_g_scales": [1, 1.3], "terrain_mask_sharpness": 3, "terrain_mask_scale": 1})", "c.json"),
      "T3", 4);
  EXPECT_EQ(scaled.terrain.seed, preset.seed);  // the same realization, recalibrated
  EXPECT_EQ(scaled.terrain.mask_sharpness, 3);  // T3's mask before its calibration is still reachable
  EXPECT_EQ(scaled.terrain.mask_scale, 1);
  EXPECT_EQ(plain.terrain.mask_scale, preset.mask_scale);
  EXPECT_EQ(plain.terrain.mask_offset, 0);
  EXPECT_EQ(campaign_world(parse_campaign(base + R"(, "terrain_mask_offset": 0.25})", "c.json"), "T3", 4).terrain.mask_offset, 0.25);
  EXPECT_DOUBLE_EQ(scaled.terrain.layers[0].G, preset.layers[0].G);
  EXPECT_DOUBLE_EQ(scaled.terrain.layers[1].G, 1.3 * preset.layers[1].G);
  // A steeper mask alone makes another surface (the same phases, the patches weighted anew).
  TerrainSpec a = preset, b = preset;
  a.size = b.size = 20;
  b.mask_sharpness = 2 * a.mask_sharpness;
  const Heightmap ha = generate_terrain(a), hb = generate_terrain(b);
  double most = 0;
  for (std::size_t k = 0; k < ha.z.size(); ++k) most = std::max(most, std::abs(double(ha.z[k]) - hb.z[k]));
  EXPECT_GT(most, 1e-3);
  // An offset gives the patches more of the map: the surface is rougher on average.
  TerrainSpec c = preset;
  c.size = 20;
  c.mask_offset = 1;
  const Heightmap hc = generate_terrain(c);
  const auto bumpiness = [](const Heightmap& h) {  // summed |second difference| along x
    double sum = 0;
    for (int y = 0; y < h.ny; ++y)
      for (int x = 1; x + 1 < h.nx; ++x) {
        const std::size_t k = static_cast<std::size_t>(y) * h.nx + x;
        sum += std::abs(double(h.z[k - 1]) - 2 * h.z[k] + h.z[k + 1]);
      }
    return sum;
  };
  EXPECT_GT(bumpiness(hc), bumpiness(ha));
}

TEST(Campaign, TerrainSeedsMultiplyTheTrialsAndNameTheirKeys) {
  const CampaignPlan p = parse_campaign(R"({"terrains": ["T1", "T2"], "repetitions": 2, "missions_per_terrain": 3,
    "parameter_sets": [{"preset": "PS3"}], "terrain_seeds": [4, 9], "mission_separation_m": 7, "split": "test",
    "straight_line_baseline": true, "seed": 1})", "c.json");
  EXPECT_EQ(p.split, "test");
  EXPECT_DOUBLE_EQ(p.mission_separation_m, 7);
  ASSERT_EQ(p.terrain_seeds, (std::vector<uint64_t>{4, 9}));
  EXPECT_EQ(p.trials.size(), 2u * 2u * 3u * (2u + 1u));  // terrains x seeds x missions x (reps + baseline)
  std::set<std::string> keys;
  for (const auto& t : p.trials) {
    keys.insert(t.key);
    EXPECT_EQ(t.key.substr(0, t.key.find('/')), t.terrain + "s" + std::to_string(t.terrain_seed));
  }
  EXPECT_EQ(keys.size(), p.trials.size());
  EXPECT_EQ(p.trials[0].key, "T1s4/M1/PS3/r1");
  // Sets in rotation: 2 of 5 sets per mission, each set on 2/5 of the missions, every set used.
  const CampaignPlan rot = parse_campaign(R"({"terrains": ["T1"], "repetitions": 1, "missions_per_terrain": 5,
    "parameter_sets": [{"preset": "PS1"}, {"preset": "PS2"}, {"preset": "PS3"}, {"preset": "PS4"}, {"preset": "PS5"}],
    "sets_per_mission": 2, "straight_line_baseline": true})", "c.json");
  EXPECT_EQ(rot.trials.size(), 5u * 2u + 5u);
  std::map<int, int> per_set, per_mission;
  for (const auto& t : rot.trials)
    if (!rot.sets[t.set].straight_line) ++per_set[t.set], ++per_mission[t.mission];
  for (int s = 0; s < 5; ++s) EXPECT_EQ(per_set[s], 2) << s;
  for (int m = 1; m <= 5; ++m) EXPECT_EQ(per_mission[m], 2) << m;
  EXPECT_EQ(rot.trials[0].key, "T1/M1/PS1/r1");
  EXPECT_EQ(rot.trials[1].key, "T1/M1/PS2/r1");
  // Without terrain_seeds: the presets' own surfaces, keys as before.
  const CampaignPlan one = parse_campaign(R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}]})", "c.json");
  EXPECT_EQ(one.terrain_seeds, (std::vector<uint64_t>{0}));
  EXPECT_EQ(one.trials[0].key, "T1/M1/PS3/r1");
}

// Progress lines count the planned trials and the straight line apart: one SR of both would
// mix the study's two figures.
TEST(Campaign, ATallyOfResultsKeepsThePlannedTrialsAndTheStraightLineApart) {
  const std::string path = ::testing::TempDir() + "tally_results.csv";
  std::string header = results_header();
  header.pop_back();
  std::vector<std::string> names;
  for (std::size_t a = 0, b; a <= header.size(); a = b + 1) {
    b = header.find(',', a);
    if (b == std::string::npos) b = header.size();
    names.push_back(header.substr(a, b - a));
  }
  const auto row = [&](bool straight, const std::string& outcome) {
    std::string out;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (i) out += ",";
      if (names[i] == "straight_line") out += straight ? "1" : "0";
      if (names[i] == "outcome") out += outcome;
      if (names[i] == "failure_reason") out += "\"stuck, near 1, 2\"";  // a quoted comma
    }
    return out + "\n";
  };
  {
    std::ofstream f(path);
    f << results_header() << row(false, "success") << row(false, "stuck") << row(false, "success") << row(true, "success")
      << row(true, "rolled_over") << "T1/M9/PS3/r1,torn";
  }
  const ResultsTally t = tally_results(path);
  EXPECT_EQ(t.rows, 5u);
  EXPECT_EQ(t.planned, 3u);
  EXPECT_EQ(t.planned_ok, 2u);
  EXPECT_EQ(t.straight, 2u);
  EXPECT_EQ(t.straight_ok, 1u);
  EXPECT_EQ(t.line(), "SR 0.667 of 3 planned, straight line 0.500 of 2");
  EXPECT_EQ(tally_results(path + ".missing").rows, 0u);
}

TEST(Campaign, PlanOptionsBesideThePapersAreReadAndDefaultToThePapers) {
  const CampaignPlan p = parse_campaign(R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}],
    "birrt_max_iterations": 200000, "refine_time_s": 1.5, "tracking_margin_m": 0.2, "partial_extensions": true,
    "w_turn": 1, "dry_run_plans": 3, "allow_untraversable_start": true, "drift_margin_m": 0.3, "refine_evaluations": 200000,
    "dry_run_weak_friction": 0.6, "w_terrain": 1.5, "dry_run_start_offsets": [0.02, 0.05], "ta_cost_limit": 0.8,
    "dry_run_min_progress_m": 1.2, "slide_per_roll": 2.5, "dry_run_sharpen": 1, "dry_run_keep_out_m": 1.5,
    "live_scan_every_m": 5, "dry_run_every_drive": true, "dry_run_cautious_margin": 0.8, "dry_run_hole_fill": "lowest",
    "drive_recoveries": 2, "birrt_focus_iterations": 0})",
                                       "c.json");
  EXPECT_EQ(p.dry_run_plans, 3);
  EXPECT_EQ(p.birrt_focus_iterations, 0);  // set, to none
  EXPECT_DOUBLE_EQ(p.dry_run_min_progress, 1.2);
  EXPECT_DOUBLE_EQ(p.dry_run_sharpen, 1);
  EXPECT_DOUBLE_EQ(p.dry_run_keep_out, 1.5);
  EXPECT_DOUBLE_EQ(p.live_scan_every, 5);
  EXPECT_TRUE(p.dry_run_every_drive);
  EXPECT_DOUBLE_EQ(p.dry_run_cautious_margin, 0.8);
  EXPECT_EQ(p.dry_run_hole_fill, HoleFill::Lowest);
  EXPECT_EQ(p.drive_recoveries, 2);
  EXPECT_EQ(p.dry_run_start_offsets, (std::vector<double>{0.02, 0.05}));
  EXPECT_DOUBLE_EQ(p.ta_cost_limit, 0.8);
  EXPECT_DOUBLE_EQ(p.slide_per_roll, 2.5);
  EXPECT_DOUBLE_EQ(p.dry_run_weak_friction, 0.6);
  EXPECT_EQ(p.refine_evaluations, 200000);
  EXPECT_TRUE(p.allow_untraversable_start);
  EXPECT_DOUBLE_EQ(p.drift_margin_m, 0.3);
  EXPECT_EQ(p.birrt_max_iterations, 200000);
  EXPECT_DOUBLE_EQ(p.w_turn, 1);
  EXPECT_DOUBLE_EQ(p.w_terrain, 1.5);
  EXPECT_DOUBLE_EQ(p.refine_time_s, 1.5);
  EXPECT_DOUBLE_EQ(p.tracking_margin_m, 0.2);
  EXPECT_TRUE(p.partial_extensions);
  const CampaignPlan paper = parse_campaign(R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}]})", "c.json");
  EXPECT_EQ(paper.birrt_max_iterations, 0);  // the planner's default
  EXPECT_FALSE(paper.birrt_focus_iterations);  // the profile's
  EXPECT_EQ(paper.refine_time_s, 0);
  EXPECT_EQ(paper.refine_evaluations, 0);
  EXPECT_EQ(paper.tracking_margin_m, 0);
  EXPECT_EQ(paper.w_turn, 0);
  EXPECT_EQ(paper.w_terrain, 0);
  EXPECT_EQ(paper.dry_run_plans, 0);  // the paper's trial: the first plan driven as it comes
  EXPECT_EQ(paper.dry_run_weak_friction, 0);  // dry runs' default twin (0.8)
  EXPECT_TRUE(paper.dry_run_start_offsets.empty());
  EXPECT_EQ(paper.ta_cost_limit, 0);
  EXPECT_FALSE(paper.allow_untraversable_start);
  EXPECT_EQ(paper.drift_margin_m, 0);
  EXPECT_EQ(paper.slide_per_roll, 0);
  EXPECT_EQ(paper.dry_run_sharpen, 0);  // dry runs on the map's heightmap only
  EXPECT_FALSE(paper.no_capability_search);
  EXPECT_EQ(paper.dry_run_keep_out, 0);
  EXPECT_FALSE(paper.dry_run_every_drive);  // dry runs stop at the first failed drive
  EXPECT_EQ(paper.dry_run_cautious_margin, 0);  // replans ask as the first plan did
  EXPECT_EQ(paper.dry_run_hole_fill, HoleFill::Mean);  // shadows bridged at their rim's mean
  EXPECT_EQ(paper.live_scan_every, 0);  // the paper's trial: one plan, driven as it comes
  EXPECT_EQ(paper.drive_recoveries, 0);  // the paper's trial: a stall ends it stuck
  const CampaignPlan off = parse_campaign(R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}],
    "server_profile": "husky", "no_capability_search": true})", "c.json");
  EXPECT_TRUE(off.no_capability_search);
}

TEST(Campaign, TheMeasuredProfilesMarginAndRoughClimbAreReadAndNeedThatProfile) {
  const std::string base = R"({"terrains": ["T1"], "repetitions": 1, "parameter_sets": [{"preset": "PS3"}])";
  const CampaignPlan p = parse_campaign(base + R"(, "vehicle_profile": "measured", "measured_margin": 0.9, "rough_climb": true})", "c.json");
  EXPECT_DOUBLE_EQ(p.measured_margin, 0.9);
  EXPECT_TRUE(p.rough_climb);
  const CampaignPlan d = parse_campaign(base + R"(, "vehicle_profile": "measured"})", "c.json");
  EXPECT_DOUBLE_EQ(d.measured_margin, 0.8);
  EXPECT_FALSE(d.rough_climb);
  const auto field_of = [&](const std::string& extra) {
    try {
      parse_campaign(base + extra + "}", "c.json");
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field_of(R"(, "rough_climb": true)"), "rough_climb");  // the paper's profile has no such figure
  EXPECT_EQ(field_of(R"(, "measured_margin": 0.9)"), "measured_margin");
  EXPECT_EQ(field_of(R"(, "vehicle_profile": "measured", "measured_margin": 1.5)"), "measured_margin");
}

}  // namespace
}  // namespace muons::sim
