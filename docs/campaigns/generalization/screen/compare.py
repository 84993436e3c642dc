#!/usr/bin/env python3
"""Compares screen campaigns against the train campaign on the trials they share (same keys,
so the same missions, parameter sets and seeds): SR per terrain, failure causes, and how many
trials each screen turned from failure to success and back. Train rows only. Usage:
  compare.py TRAIN.csv NAME=SCREEN.csv [NAME=SCREEN.csv ...] [--out FILE.md]"""
import argparse, sys
import pandas as pd

ap = argparse.ArgumentParser()
ap.add_argument("train")
ap.add_argument("screens", nargs="+", help="NAME=results.csv")
ap.add_argument("--out")
a = ap.parse_args()


def load(path):
    d = pd.read_csv(path)
    d = d[d.straight_line == 0].copy()
    d["success"] = d.outcome == "success"
    d["cause"] = d.apply(lambda r: "success" if r.success else (str(r.failure_reason).split(":")[0] if r.outcome == "plan_failed" else r.outcome), axis=1)
    return d.set_index("key")


train = load(a.train)
screens = {}
for s in a.screens:
    name, path = s.split("=", 1)
    screens[name] = load(path)
keys = train.index
for d in screens.values():
    keys = keys.intersection(d.index)
if len(keys) == 0:
    sys.exit("compare.py: the screens share no trial with the train campaign")
lines = [f"{len(keys)} planned trials shared by the train campaign and every screen.", ""]
configs = {"train (as run)": train.loc[keys], **{n: d.loc[keys] for n, d in screens.items()}}
terrains = sorted(train.loc[keys, "terrain"].unique())
lines += ["| configuration | " + " | ".join(f"SR {t}" for t in terrains) + " | SR all | better | worse | median PT (ms) |",
          "|---|" + "---:|" * (len(terrains) + 4)]
base = configs["train (as run)"]
for name, d in configs.items():
    srs = [f"{d[d.terrain == t].success.mean():.3f}" for t in terrains]
    better = int((d.success & ~base.success).sum())
    worse = int((~d.success & base.success).sum())
    lines.append(f"| {name} | " + " | ".join(srs) + f" | {d.success.mean():.3f} | {better} | {worse} | {d.pt_ms.median():.0f} |")
lines += ["", "Failures by cause (trials):", "", "| configuration | causes |", "|---|---|"]
for name, d in configs.items():
    c = d[~d.success].groupby(["terrain", "cause"]).size()
    lines.append(f"| {name} | " + "; ".join(f"{t} {k} {v}" for (t, k), v in c.items()) + " |")
text = "\n".join(lines) + "\n"
print(text)
if a.out:
    open(a.out, "w").write(text)
