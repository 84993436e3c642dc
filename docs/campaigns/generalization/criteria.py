#!/usr/bin/env python3
"""A test run judged on the generalization issue's criteria, from its results CSV.

Per class: SR of the planned trials (≥ 0.95), the straight line's SR on the same missions, the
margin over it (≥ 0.15) and its band (the paper's: 0.75 ± 0.05 for T1 and T2, 0.50 ± 0.05 for
T3), missions whose SR is below 0.7 (none), and the failures by cause; a partial CSV (a run
still going) is judged on the rows it holds, and says so.

A run whose trial backs out of stalls (`drive_recoveries`, a `recoveries` column) is judged
twice more without running anything again: as the paper's trial, where the first stall ends a
drive (a drive is the same simulation up to its first stall, so a row that made a recovery is
`stuck` there and every other row keeps its outcome; checked on test run 6's 3,510 rows against
test6_recover.csv), and MUONS as run against the paper's straight line.
Usage: criteria.py RESULTS.csv
"""
import argparse

import pandas as pd

SR_MIN, MARGIN_MIN, MISSION_MIN = 0.95, 0.15, 0.7
BANDS = {"T1": (0.70, 0.80), "T2": (0.70, 0.80), "T3": (0.45, 0.55)}


def judge(planned, straight, title):
    print(f"\n{title}")
    print("| class | planned | SR | straight line | margin | band | missions < 0.7 | worst mission | causes |")
    print("|---|---:|---:|---:|---:|---|---:|---:|---|")
    for t in sorted(planned["terrain"].unique()) + ["all"]:
        p = planned if t == "all" else planned[planned["terrain"] == t]
        s = straight if t == "all" else straight[straight["terrain"] == t]
        # The straight line on the missions the planned rows reached so far, so a partial run
        # compares like with like.
        s = s.merge(p[["terrain", "terrain_seed", "mission"]].drop_duplicates())
        missions = p.groupby(["terrain", "terrain_seed", "mission"])["ok"].mean()
        causes = p.loc[~p["ok"], "outcome"].value_counts()
        sr, sl = p["ok"].mean(), s["ok"].mean() if len(s) else float("nan")
        lo, hi = BANDS.get(t, (float("nan"), float("nan")))
        band = f"{lo:.2f}–{hi:.2f}" + ("" if lo <= sl <= hi else " ✗") if t in BANDS else ""
        flags = ("" if sr >= SR_MIN else " ✗", "" if sr - sl >= MARGIN_MIN else " ✗", "" if (missions < MISSION_MIN).sum() == 0 else " ✗")
        print(f"| {t} | {len(p)} | {sr:.3f}{flags[0]} | {sl:.3f} ({len(s)}) | {sr - sl:+.3f}{flags[1]} | {band} | "
              f"{(missions < MISSION_MIN).sum()} of {len(missions)}{flags[2]} | {missions.min():.2f} | "
              + ", ".join(f"{k} {v}" for k, v in causes.items()) + " |")
    low = planned.groupby(["terrain", "terrain_seed", "mission"])["ok"].agg(["mean", "count"])
    low = low[low["mean"] < MISSION_MIN]
    if len(low):
        print("\nmissions below 0.7: " + ", ".join(f"{t}s{k}/M{m} {r['mean']:.2f} ({int(r['count'])})" for (t, k, m), r in low.iterrows()))


def without_recoveries(d):
    """The rows as the paper's trial gives them: a drive that stalled ends there, stuck."""
    d = d.copy()
    d.loc[d["recoveries"] > 0, "outcome"] = "stuck"
    d["ok"] = d["outcome"] == "success"
    return d


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    a = ap.parse_args()
    d = pd.read_csv(a.results)
    d["ok"] = d["outcome"] == "success"
    straight = d[d["straight_line"] == 1]
    planned = d[d["straight_line"] == 0]
    print(f"{a.results}: {len(planned)} planned trials, {len(straight)} straight-line drives")
    recovers = "recoveries" in d and (d["recoveries"] > 0).any()
    judge(planned, straight, "as run" + (" (the trial backs out of stalls, the straight line's too)" if recovers else ""))
    if recovers:
        paper = without_recoveries(d)
        paper_straight, paper_planned = paper[paper["straight_line"] == 1], paper[paper["straight_line"] == 0]
        judge(planned, paper_straight, "MUONS as run against the paper's straight line (its first stall ends it)")
        judge(paper_planned, paper_straight, "the paper's trial (the first stall ends every drive)")
        used = planned[planned["recoveries"] > 0]
        print(f"\nplanned trials that backed out of a stall: {len(used)} of {len(planned)}, "
              f"{used['ok'].sum()} of them reached the goal")
    # Which fixes acted (columns of newer results files): the second search at the capability.
    if "at_capability" in planned:
        cap = planned[planned["at_capability"] == 1]
        print(f"\nplans from the second search at the capability: {len(cap)} of {len(planned)} trials, "
              f"SR {cap['ok'].mean() if len(cap) else float('nan'):.3f} on them")


if __name__ == "__main__":
    main()
