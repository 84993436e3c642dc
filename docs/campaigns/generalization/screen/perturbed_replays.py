#!/usr/bin/env python3
"""Are failed drives robust failures or coin flips? Replays driven plans slightly perturbed.

For each results CSV (its .paths.jsonl beside it, written at full precision or not), the
failed drives and as many successful ones (a seeded sample) are driven again with
`muons-sim drive`: as recorded, and with the first waypoint moved 2 and 5 cm to either side
of the first segment (or, with --perturb speed, at 0.98, 0.99, 1.01 and 1.02 times the
tracker's speed; --successes N samples N successful drives instead). With --on-map the replays run on the dry runs' heightmap of the lidar
map instead of the terrain. Prints, per original outcome, how many of the 5 replays reach the
goal. Usage:

  perturbed_replays.py --muons-sim build/sim/muons-sim --cache-dir CACHE [--on-map]
      [--perturb start|speed] [--successes N] [--drive-recoveries N] A.csv [B.csv ...]
"""
import argparse
import collections
import csv
import json
import math
import os
import random
import subprocess
import sys
import tempfile

OFFSETS = (0.0, -0.05, -0.02, 0.02, 0.05)  # m, across the first segment
SPEED_SCALES = (1.0, 0.98, 0.99, 1.01, 1.02)  # times the tracker's speed


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--muons-sim", required=True)
    ap.add_argument("--cache-dir", required=True)
    ap.add_argument("--on-map", action="store_true")
    ap.add_argument("--seed", type=int, default=1, help="of the sample of successful drives")
    ap.add_argument("--perturb", choices=("start", "speed"), default="start")
    ap.add_argument("--successes", type=int, default=0, help="successful drives sampled (default: as many as failed)")
    ap.add_argument("--drive-recoveries", type=int, default=0, help="as the campaign's drive_recoveries")
    ap.add_argument("results", nargs="+")
    a = ap.parse_args()
    by_label = collections.defaultdict(list)
    for results in a.results:
        paths = {}
        for line in open(results + ".paths.jsonl"):
            p = json.loads(line)
            paths[p["key"]] = p["waypoints"]
        rows = [r for r in csv.DictReader(open(results))
                if r["straight_line"] == "0" and r["outcome"] != "plan_failed" and len(paths.get(r["key"], [])) >= 2]
        failed = [r for r in rows if r["outcome"] != "success"]
        ok = sorted((r for r in rows if r["outcome"] == "success"), key=lambda r: r["key"])
        ok = random.Random(a.seed).sample(ok, min(len(ok), a.successes or len(failed)))
        for r in failed + ok:
            w = paths[r["key"]]
            (x0, y0), (x1, y1) = w[0], w[1]
            length = math.hypot(x1 - x0, y1 - y0) or 1.0
            nx, ny = -(y1 - y0) / length, (x1 - x0) / length
            for i, d in enumerate(OFFSETS if a.perturb == "start" else SPEED_SCALES):
                key = "|".join([results, r["key"], r["outcome"], str(d)])
                start = [x0 + d * nx, y0 + d * ny] if a.perturb == "start" else [x0, y0]
                by_label[(r["key"].split("/")[0], i)].append({"key": key, "waypoints": [start] + w[1:]})
    replays = collections.defaultdict(list)
    with tempfile.TemporaryDirectory() as tmp:
        for (label, i), paths in sorted(by_label.items()):
            terrain, seed = label.split("s") if "s" in label else (label, "0")
            f = os.path.join(tmp, f"{label}-{i}.jsonl")
            with open(f, "w") as out:
                out.writelines(json.dumps(p) + "\n" for p in paths)
            cmd = [a.muons_sim, "drive", "--terrain", terrain, "--terrain-seed", seed, "--cache-dir", a.cache_dir,
                   "--paths-file", f, "--json", "--threads", "1", "--drive-recoveries", str(a.drive_recoveries)]
            cmd += ["--on-map"] if a.on_map else []
            cmd += ["--speed-scale", str(SPEED_SCALES[i])] if a.perturb == "speed" else []
            run = subprocess.run(cmd, capture_output=True, text=True)
            if run.returncode not in (0, 1):
                sys.exit(f"muons-sim drive on {label}: {run.stderr}")
            for line in run.stdout.splitlines():
                j = json.loads(line)
                results, key, outcome, _ = j["key"].split("|")
                replays[(results, key, outcome)].append(j["outcome"] == "success")
            print(f"{label} ({i + 1} of {len(OFFSETS)}): {len(paths)} replays", file=sys.stderr)
    where = "the lidar map's heightmap (dry runs)" if a.on_map else "the terrain"
    how = "the start 2 and 5 cm to either side" if a.perturb == "start" else "at 0.98, 0.99, 1.01 and 1.02 times the speed"
    print(f"Replays on {where}, {len(OFFSETS)} per drive (as recorded, and {how})\n")
    print("| drive's outcome | drives | replays reaching the goal | drives with 5 of 5 | 0 of 5 |")
    print("|---|---:|---:|---:|---:|")
    for label, pick in (("success", lambda o: o == "success"), ("failed", lambda o: o != "success")):
        runs = [v for (_, _, o), v in replays.items() if pick(o)]
        n = sum(len(v) for v in runs)
        print(f"| {label} | {len(runs)} | {sum(map(sum, runs)) / max(1, n):.3f} | "
              f"{sum(all(v) for v in runs)} | {sum(not any(v) for v in runs)} |")


if __name__ == "__main__":
    main()
