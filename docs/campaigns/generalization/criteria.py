#!/usr/bin/env python3
"""A test run judged on the generalization issue's criteria, from its results CSV.

Per class: SR of the planned trials (≥ 0.95), the straight line's SR on the same missions and
the margin over it (≥ 0.15), missions whose SR is below 0.7 (none), and the failures by
cause; a partial CSV (a run still going) is judged on the rows it holds, and says so.
Usage: criteria.py RESULTS.csv
"""
import argparse

import pandas as pd

SR_MIN, MARGIN_MIN, MISSION_MIN = 0.95, 0.15, 0.7


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    a = ap.parse_args()
    d = pd.read_csv(a.results)
    d["ok"] = d["outcome"] == "success"
    straight = d[d["straight_line"] == 1]
    planned = d[d["straight_line"] == 0]
    print(f"{a.results}: {len(planned)} planned trials, {len(straight)} straight-line drives")
    print("| class | planned | SR | straight line | margin | missions < 0.7 | worst mission | causes |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    for t in sorted(planned["terrain"].unique()) + ["all"]:
        p = planned if t == "all" else planned[planned["terrain"] == t]
        s = straight if t == "all" else straight[straight["terrain"] == t]
        # The straight line on the missions the planned rows reached so far, so a partial run
        # compares like with like.
        s = s.merge(p[["terrain", "terrain_seed", "mission"]].drop_duplicates())
        missions = p.groupby(["terrain", "terrain_seed", "mission"])["ok"].mean()
        causes = p.loc[~p["ok"], "outcome"].value_counts()
        sr, sl = p["ok"].mean(), s["ok"].mean() if len(s) else float("nan")
        flags = ("" if sr >= SR_MIN else " ✗", "" if sr - sl >= MARGIN_MIN else " ✗", "" if (missions < MISSION_MIN).sum() == 0 else " ✗")
        print(f"| {t} | {len(p)} | {sr:.3f}{flags[0]} | {sl:.3f} ({len(s)}) | {sr - sl:+.3f}{flags[1]} | "
              f"{(missions < MISSION_MIN).sum()} of {len(missions)}{flags[2]} | {missions.min():.2f} | "
              + ", ".join(f"{k} {v}" for k, v in causes.items()) + " |")
    low = planned.groupby(["terrain", "terrain_seed", "mission"])["ok"].agg(["mean", "count"])
    low = low[low["mean"] < MISSION_MIN]
    if len(low):
        print("\nmissions below 0.7: " + ", ".join(f"{t}s{k}/M{m} {r['mean']:.2f} ({int(r['count'])})" for (t, k, m), r in low.iterrows()))
    # Which fixes acted (columns of newer results files): the second search at the capability.
    if "at_capability" in planned:
        cap = planned[planned["at_capability"] == 1]
        print(f"\nplans from the second search at the capability: {len(cap)} of {len(planned)} trials, "
              f"SR {cap['ok'].mean() if len(cap) else float('nan'):.3f} on them")


if __name__ == "__main__":
    main()
