#!/usr/bin/env python3
"""Median excess against time budget, MUONS beside each OMPL planner.

Reads the CSV written by `muons-bench-ompl --curves FILE` and writes a PNG:
  bench/plot_budgets.py /tmp/curves.csv docs/figures/ompl_budgets.png
Excess is the path's length along the surface (sampled every metre) minus the 35 m straight
line, over the missions each planner solved; the marker size shows its success rate. Both
axes are logarithmic.
"""
import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("curves", help="CSV from muons-bench-ompl --curves")
    ap.add_argument("png", help="output PNG")
    ap.add_argument("--measure", default="length_m", choices=["length_m", "fine_length_m", "chord_length_m"],
                    help="which length (default: along the surface every metre)")
    args = ap.parse_args()
    try:
        df = pd.read_csv(args.curves)
    except (OSError, pd.errors.ParserError) as e:
        print(f"plot_budgets: cannot read {args.curves}: {e}", file=sys.stderr)
        return 2
    need = {"budget_s", "planner", "solved", args.measure}
    if not need <= set(df.columns):
        print(f"plot_budgets: {args.curves} lacks columns {sorted(need - set(df.columns))}", file=sys.stderr)
        return 2
    df["excess"] = df[args.measure] - 35.0
    fig, ax = plt.subplots(figsize=(7.5, 4.8), dpi=120)
    for name, g in df.groupby("planner", sort=False):
        rows = []
        for budget, b in g.groupby("budget_s"):
            solved = b[b.solved == 1]
            rows.append((budget * 1000, solved.excess.median() if len(solved) else float("nan"), len(solved) / len(b)))
        x, y, sr = zip(*sorted(rows))
        muons = name.startswith("MUONS")
        (line,) = ax.plot(x, y, "-" if muons else "--", linewidth=2.2 if muons else 1.4, label=name)
        ax.scatter(x, y, s=[10 + 40 * s for s in sr], color=line.get_color())
    ax.set_xscale("log")
    ax.set_yscale("log")  # RRTConnect's 13 m would flatten everything else
    ax.set_xlabel("time budget per plan (ms)")
    label = {"length_m": "along the surface, every 1 m", "fine_length_m": "along the surface, every 0.1 m",
             "chord_length_m": "straight between waypoints"}[args.measure]
    ax.set_ylabel(f"median excess over 35 m (m; {label})")
    ax.set_title("Path quality against time: MUONS and OMPL, same terrain, same TA")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2, loc="center right")
    fig.tight_layout()
    fig.savefig(args.png)
    print(f"plot_budgets: wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
