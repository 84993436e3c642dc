#!/usr/bin/env python3
"""How near TA's limits the driven plans of screen runs pass, by outcome.

For each results CSV (with its .paths.jsonl beside it), every map's paths are checked with
`muons-plan --check-paths` for a vehicle profile, and the largest and mean TA cost along
each path are set against the trial's outcome: do the plans that fail drive nearer the
limits than those that succeed? With --drift-margin M each path is checked with the vehicle
displaced M m to either side too, and its failing edges per TA sample (failing_share) say how much of it
runs beside ground TA refuses. With --truth-dir the paths are checked on the ground truth
instead (DIR/<label>.pcd, written by `muons-sim map --truth-out`). Usage:

  path_ta.py --muons-plan build/planner/muons-plan --cache-dir CACHE|--truth-dir DIR [--vehicle husky]
             [--drift-margin M] [--terrain T3] [--vehicle-flags "..."] A.csv [B.csv ...]
"""
import argparse
import csv
import glob
import json
import os
import subprocess
import sys
import tempfile


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--muons-plan", required=True)
    ap.add_argument("--cache-dir", help="the campaign's map cache (LABEL-*.pcd with .checksum)")
    ap.add_argument("--vehicle", default="husky")
    ap.add_argument("--drift-margin", type=float, default=0, help="m (0: the profile's own)")
    ap.add_argument("--terrain", help="only this class's maps (e.g. T3)")
    ap.add_argument("--truth-dir", help="check on DIR/<label>.pcd, the ground truth, not the lidar map")
    ap.add_argument("--vehicle-flags", default="", help='more muons-plan vehicle flags, e.g. "--ground-clearance 0.159"')
    ap.add_argument("results", nargs="+")
    a = ap.parse_args()
    if not a.cache_dir and not a.truth_dir:
        ap.error("give --cache-dir (the lidar maps) or --truth-dir (the ground truth)")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for results in a.results:
            trials = list(csv.DictReader(open(results)))
            paths = {}
            for line in open(results + ".paths.jsonl"):
                p = json.loads(line)
                paths[p["key"]] = line
            by_map = {}
            for t in trials:
                if t["straight_line"] == "0" and t["key"] in paths:
                    by_map.setdefault((t["key"].split("/")[0], t["map_checksum"]), []).append(t)
            for (label, checksum), ts in sorted(by_map.items()):
                if a.terrain and not label.startswith(a.terrain):
                    continue
                if a.truth_dir:
                    maps = [os.path.join(a.truth_dir, label + ".pcd")]
                else:
                    maps = [f[: -len(".checksum")] for f in glob.glob(os.path.join(a.cache_dir, label + "-*.pcd.checksum"))
                            if open(f).read().strip() == checksum]
                if not maps:
                    sys.exit(f"no map of {label} with checksum {checksum} in {a.cache_dir}")
                todo = os.path.join(tmp, label + ".jsonl")
                with open(todo, "w") as f:
                    f.writelines(paths[t["key"]] for t in ts)
                drift = ["--drift-margin", str(a.drift_margin)] if a.drift_margin > 0 else []
                out = subprocess.run([a.muons_plan, "--map", maps[0], "--check-paths", todo, "--vehicle", a.vehicle,
                                      "--json"] + drift + a.vehicle_flags.split(), capture_output=True, text=True)
                if out.returncode not in (0, 1):
                    sys.exit(f"muons-plan on {label}: {out.stderr}")
                checked = {j["key"]: j for j in map(json.loads, out.stdout.splitlines()) if "max_ta_cost" in j}
                for j in checked.values():
                    j["failing_share"] = j["failing_edges"] / max(1, j["samples"])
                for t in ts:
                    if t["key"] in checked:
                        rows.append((t["outcome"], checked[t["key"]]))
                print(f"{results}: {label}: {len(checked)} paths", file=sys.stderr)
    ok = [j for o, j in rows if o == "success"]
    bad = [j for o, j in rows if o not in ("success", "plan_failed")]

    def median(v):
        v = sorted(v)
        return v[len(v) // 2] if v else float("nan")

    def auc(key):  # P(a failed drive's path scores above a successful one's)
        s = [j[key] for j in ok]
        f = [j[key] for j in bad]
        return sum((x > y) + 0.5 * (x == y) for x in f for y in s) / max(1, len(f) * len(s))

    print(f"paths: {len(ok)} driven to success, {len(bad)} driven and failed")
    print("| | success | failed drives | AUC (failed above success) |")
    print("|---|---:|---:|---:|")
    for key in ("max_ta_cost", "mean_ta_cost", "failing_share"):
        print(f"| median {key} | {median([j[key] for j in ok]):.3f} | {median([j[key] for j in bad]):.3f} | {auc(key):.3f} |")
    print("\n| a limit on the largest TA cost | successful paths above it | failed drives' paths above it |")
    print("|---:|---:|---:|")
    for c in (0.7, 0.75, 0.8, 0.85, 0.9):
        fs = sum(j["max_ta_cost"] > c for j in ok) / max(1, len(ok))
        ff = sum(j["max_ta_cost"] > c for j in bad) / max(1, len(bad))
        print(f"| {c:.2f} | {fs:.3f} | {ff:.3f} |")


if __name__ == "__main__":
    main()
