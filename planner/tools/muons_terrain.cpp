// muons-terrain: writes a procedural rough terrain as a point-cloud map.
#include <cstdio>
#include <iostream>

#include "cli_args.hpp"
#include "muons/error.hpp"
#include "muons/point_cloud_io.hpp"
#include "muons/synthetic_terrain.hpp"

namespace {
const char* kUsage = R"(usage: muons-terrain --out FILE [options]
Writes a procedural rough terrain (rolling base, steep mounds, rocks) as a point cloud.
  --out FILE          output file (.pcd, .ply or .xyz raw float32)
  --size M            square side in metres, centred on the origin (default 100)
  --spacing M         sample spacing in metres (default 0.1)
  --seed N            random seed (default 1)
  --relief M          amplitude of the rolling base (default 3)
  --mounds N          steep mounds (default size^2/250)
  --rocks N           rocks (default size^2/25)
  --keep-clear X,Y[,R]  no mounds or rocks within R (default 3) m of (X, Y); repeatable
  --sample M          sample only the central M x M m of the --size terrain (the same surface:
                      a small map of a site, to compare plans on the two)
)";
}

int main(int argc, char** argv) {
  using namespace muons;
  try {
    if (cli::print_version_if_asked(argc, argv, "muons-terrain")) return 0;
    if (cli::wants_help(argc, argv)) {
      std::cout << kUsage;
      return 0;
    }
    cli::Args args(argc, argv, {"out", "size", "spacing", "seed", "relief", "mounds", "rocks", "keep-clear", "sample"}, {});
    synthetic::RoughTerrainOptions o;
    const std::string out = args.require("out");
    if (auto v = args.get("size")) o.size = cli::parse_double("--size", *v);
    if (auto v = args.get("spacing")) o.spacing = cli::parse_double("--spacing", *v);
    if (auto v = args.get("seed")) o.seed = cli::parse_seed("--seed", *v);
    if (auto v = args.get("relief")) o.relief = cli::parse_double("--relief", *v);
    if (auto v = args.get("mounds")) o.mounds = static_cast<int>(cli::parse_int("--mounds", *v, 0, 1000000));
    if (auto v = args.get("rocks")) o.rocks = static_cast<int>(cli::parse_int("--rocks", *v, 0, 10000000));
    for (const auto& k : args.all("keep-clear")) {
      auto xyr = cli::parse_list("--keep-clear", k, 2, 3);
      o.keep_clear.push_back({xyr[0], xyr[1], xyr.size() > 2 ? xyr[2] : 3.0});
      if (!(o.keep_clear.back().radius >= 0)) throw InputError("--keep-clear", "radius must be >= 0 (m), got '" + k + "'");
    }
    if (!(o.relief >= 0)) throw InputError("--relief", "must be >= 0 (m)");
    if (!(o.size > 0) || o.size > 2000) throw InputError("--size", "must be in (0, 2000] m");
    if (!(o.spacing >= 0.01)) throw InputError("--spacing", "must be >= 0.01 m");
    if ((o.size / o.spacing) * (o.size / o.spacing) > 2.0e8) throw InputError("--spacing", "gives more than 200 M points");
    double sample = o.size;
    if (auto v = args.get("sample")) sample = cli::parse_double("--sample", *v);
    if (!(sample > 0) || sample > o.size) throw InputError("--sample", "must be in (0, --size] m");
    const PointList pts = sample == o.size ? synthetic::rough_terrain(o)
                                           : synthetic::sample_heightfield(-sample / 2, -sample / 2, sample / 2, sample / 2, o.spacing,
                                                                           synthetic::rough_terrain_height(o), o.seed + 1);
    save_point_cloud(out, pts);
    std::fprintf(stderr, "muons-terrain: wrote %zu points (%.0f x %.0f m of a %.0f m terrain at %.3f m, seed %llu) to %s\n",
                 pts.size(), sample, sample, o.size, o.spacing, static_cast<unsigned long long>(o.seed), out.c_str());
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "muons-terrain: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "muons-terrain: internal error: %s\n", e.what());
    return 3;
  }
}
