#!/usr/bin/python3
"""The characterization report of a muons campaign, as the paper analyses its 30,000 trials.

    /usr/bin/python3 sim/report/muons_report.py RESULTS.csv --out DIR

Reads the results CSV of `muons-sim campaign` (and RESULTS.csv.paths.jsonl for the waypoint
heatmaps) and writes DIR/report.md with PNG figures: success and failure rates (with the
straight-line baseline), excess path length (dx) and planning time (PT) statistics for the
paper's populations, exponential fits, the paper's rank and its best/typical/worst sets,
Spearman partial correlations of the seven parameters with the metrics, waypoint heatmaps,
and a side-by-side table with the paper's published figures."""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy import stats  # noqa: E402

PARAMS = ["r_exp_birrt", "k", "r_exp_rrtstar", "alpha", "n_max_avg", "delta_max", "delta_min"]
PAPER_SUMMARY = {  # the paper's summary table (PA, T12, T3, PA')
    "PA": {"SR": 0.977, "dx_mean": 8.6, "dx_median": 5.1, "dx_iqr": 9.0, "pt_mean": 53.65, "pt_median": 30, "pt_iqr": 35},
    "T12": {"SR": 0.98, "dx_mean": 13, "dx_median": 8.8, "dx_iqr": 13.5, "pt_mean": 59.12, "pt_median": 32, "pt_iqr": 40},
    "T3": {"SR": 0.971, "dx_mean": 6.4, "dx_median": 13.5, "dx_iqr": 6.2, "pt_mean": 42.69, "pt_median": 24, "pt_iqr": 27},
    "PA'": {"SR": 0.981, "dx_mean": 6.9, "dx_median": 4.6, "dx_iqr": 7.7, "pt_mean": 35.15, "pt_median": 27, "pt_iqr": 28},
}
PAPER_PS = {  # per parameter set: dx mean, median, IQR (m); PT mean, median, IQR (s); rank
    "PS1": (12.6, 8.7, 11.6, 92, 81, 37, 0.41), "PS2": (9.5, 6.1, 9.3, 21, 19, 9, 0.55),
    "PS3": (5.9, 3.0, 5.9, 14, 12, 6, 0.72), "PS4": (11.5, 8.1, 10.2, 110, 96, 43, 0.47),
    "PS5": (5.0, 2.6, 5.6, 24, 22, 8.5, 0.72), "PS6": (5.6, 2.9, 6.1, 20, 18, 8, 0.69),
    "PS7": (7.7, 4.8, 8.3, 14, 12, 6, 0.59), "PS8": (8.0, 4.6, 7.8, 30, 28, 22.5, 0.64),
    "PS9": (7.0, 3.8, 6.4, 31, 29, 14, 0.70), "PS10": (11.2, 8.1, 9.2, 43, 41, 39, 0.50),
    "PS11": (6.1, 3.3, 6.5, 40, 36, 13, 0.69), "PS12": (7.0, 3.5, 7.1, 45, 40, 16, 0.67),
    "PS13": (8.0, 4.7, 8.6, 51, 45, 20, 0.60), "PS14": (8.9, 6.2, 8.7, 12, 12, 4, 0.50),
    "PS15": (6.7, 3.7, 6.3, 24, 21, 9, 0.71), "PS16": (10.4, 7.2, 9.1, 35, 34, 17, 0.52),
    "PS17": (6.1, 3.5, 6.3, 17, 15, 6, 0.70), "PS18": (18.8, 15.0, 13.9, 357, 200, 151, 0.17),
    "PS19": (9.7, 6.1, 9.9, 68, 59, 29, 0.54), "PS20": (5.0, 2.5, 6.0, 27, 25, 10, 0.70),
}
PAPER_STRAIGHT_LINE = {"D 2.45": 0.75, "D 2.6": 0.5}


def summary(x):
    """Mean, median, IQR, sigma, min, max of a series (NaN-free)."""
    x = np.asarray(x, dtype=float)
    if len(x) == 0:
        return dict(n=0, mean=math.nan, median=math.nan, iqr=math.nan, std=math.nan, min=math.nan, max=math.nan)
    q1, q3 = np.percentile(x, [25, 75])
    return dict(n=len(x), mean=x.mean(), median=np.median(x), iqr=q3 - q1, std=x.std(ddof=1) if len(x) > 1 else 0.0,
                min=x.min(), max=x.max())


def rank_score(fr, dx_median, dx_iqr, d):
    """The paper's Rank = 1 - FR - dx_median / d - dx_IQR / d."""
    return 1.0 - fr - dx_median / d - dx_iqr / d


def partial_spearman(x, y, controls):
    """Spearman partial correlation of x and y given the controls: the Pearson correlation of
    the residuals of rank(x) and rank(y) regressed (least squares, with intercept) on the
    controls' ranks."""
    rx, ry = stats.rankdata(x), stats.rankdata(y)
    if controls.shape[1] == 0:
        return np.corrcoef(rx, ry)[0, 1]
    rc = np.column_stack([stats.rankdata(c) for c in controls.T] + [np.ones(len(rx))])
    res_x = rx - rc @ np.linalg.lstsq(rc, rx, rcond=None)[0]
    res_y = ry - rc @ np.linalg.lstsq(rc, ry, rcond=None)[0]
    if res_x.std() < 1e-9 * rx.std() or res_y.std() < 1e-9 * ry.std():
        return math.nan  # x or y is fully explained by the controls
    return float(np.corrcoef(res_x, res_y)[0, 1])


def exponential_fit(x):
    """Exponential fit with its location at the smallest value: (1/lambda, KS statistic, p)."""
    x = np.asarray(x, dtype=float)
    if len(x) < 3:
        return math.nan, math.nan, math.nan
    loc, scale = stats.expon.fit(x, floc=x.min())
    ks = stats.kstest(x, "expon", args=(loc, scale))
    return scale, ks.statistic, ks.pvalue


def load(path):
    df = pd.read_csv(path)
    # The world ("T1", or "T1s4" on terrain seed 4) is the key's first part.
    df["world"] = df["key"].str.split("/").str[0]
    if "terrain_seed" not in df.columns:  # results made before terrain seeds
        df["terrain_seed"] = 0
    df["mission_id"] = df["world"] + "/M" + df["mission"].astype(str)
    df["success"] = df["outcome"] == "success"
    return df




def dry_run_summary(df):
    """Planned trials with dry runs (dry_runs_passed set): how many plans they asked for, how
    often the first passed, and SR by how many dry runs the driven plan passed — how well a
    dry run on the map predicts the drive on the ground. None when no trial had dry runs."""
    if "dry_runs_passed" not in df.columns:
        return None
    d = df[df["dry_runs_passed"].notna()]
    if d.empty:
        return None
    by_passed = {int(k): (len(g), float(g["success"].mean())) for k, g in d.groupby("dry_runs_passed")}
    # A plan's full count of dry runs depends on the campaign (vehicles, start offsets, the
    # sharpened map: TrialRequest::dry_runs); the most any trial's plan passed is that count.
    full = d["dry_runs_passed"].max()
    return {"trials": len(d), "plans": {int(k): int(v) for k, v in d["plans"].value_counts().sort_index().items()},
            "first_passed": float(((d["driven_plan"] == 1) & (d["dry_runs_passed"] == full)).mean()),
            "dry_runs": int(full),
            "by_passed": by_passed, "dry_run_ms_median": float(d["dry_run_wall_ms"].median()),
            "pt_ms_median": float(d["pt_ms"].median())}


def fmt(v, p=2):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.{p}f}"


class Report:
    def __init__(self, df, out, paths=None):
        self.all = df
        self.out = out
        self.paths = paths or {}
        self.base = df[df["straight_line"] == 1]
        self.df = df[df["straight_line"] == 0]
        self.lines = []
        self.d = float(self.df["distance_m"].median()) if len(self.df) else float(df["distance_m"].median())

    def w(self, s=""):
        self.lines.append(s)

    def table(self, header, rows):
        self.w("| " + " | ".join(header) + " |")
        self.w("|" + "|".join(["---"] + ["---:"] * (len(header) - 1)) + "|")
        for r in rows:
            self.w("| " + " | ".join(str(c) for c in r) + " |")
        self.w()

    def populations(self):
        """The paper's populations: PA, per terrain, T12, PA' (without the outlier mission) and
        PA'' (also without the outlier parameter set), chosen by the data."""
        df = self.df
        pops = {"PA": df}
        for t in sorted(df["terrain"].unique()):
            pops[t] = df[df["terrain"] == t]
        if {"T1", "T2"} <= set(df["terrain"]):
            pops["T12"] = df[df["terrain"].isin(["T1", "T2"])]
        ok = df[df["success"]]
        self.outlier_mission = ok.groupby("mission_id")["excess_m"].median().idxmax() if len(ok) else None
        self.outlier_set = df.groupby("set")["pt_ms"].median().idxmax() if len(df) else None
        if self.outlier_mission is not None:
            pops["PA'"] = df[df["mission_id"] != self.outlier_mission]
            pops["PA''"] = pops["PA'"][pops["PA'"]["set"] != self.outlier_set]
        return pops

    def success_section(self):
        self.w("## Success rate")
        self.w()
        self.w("SR = successes / trials; FR = 1 - SR. A trial fails when planning fails or the Husky rolls over, "
               "gets stuck, times out or leaves the map.")
        self.w()
        # Rows that say whether the start failed TA and the plan left it anyway
        # (allow_untraversable_start): without that option such a trial ends start_untraversable.
        forgiven = "start_forgiven" in self.df.columns and self.df["start_forgiven"].fillna(0).astype(bool).any()
        if forgiven:
            self.w("Starts forgiven: the start failed TA on the map and the plan left it anyway "
                   "(allow_untraversable_start); SR without that option counts those trials as failures.")
            self.w()

        def row(name, p, b):
            r = [name, len(p), fmt(p["success"].mean(), 3), fmt(1 - p["success"].mean(), 3), len(b),
                 fmt(b["success"].mean(), 3) if len(b) else "-"]
            if forgiven:
                f = p["start_forgiven"].fillna(0).astype(bool)
                r += [fmt(f.mean(), 3), fmt((p["success"] & ~f).mean(), 3)]
            return r

        rows = [row(t, self.df[self.df["terrain"] == t], self.base[self.base["terrain"] == t])
                for t in sorted(self.all["terrain"].unique())]
        rows.append(row("all", self.df, self.base))
        self.table(["terrain", "MUONS trials", "SR", "FR", "straight-line trials", "straight-line SR"] +
                   (["starts forgiven", "SR without forgiving them"] if forgiven else []), rows)
        for key, label in (("mission_id", "mission"), ("set", "parameter set")):
            g = self.df.groupby(key)
            rows = []
            for name, p in g:
                reasons = p.loc[~p["success"], "outcome"].value_counts()
                base = self.base[self.base["mission_id"] == name] if key == "mission_id" else None
                rows.append([name, len(p), fmt(p["success"].mean(), 3), fmt(1 - p["success"].mean(), 3),
                             ", ".join(f"{k} {v}" for k, v in reasons.items()) or "-"] +
                            ([fmt(base["success"].mean(), 3) if base is not None and len(base) else "-"] if key == "mission_id" else []))
            self.table([label, "trials", "SR", "FR", "failures"] + (["straight-line SR"] if key == "mission_id" else []), rows)
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
        for a, key in zip(ax, ("mission_id", "set")):
            fr = 1 - self.df.groupby(key)["success"].mean()
            a.bar(fr.index.astype(str), fr.values, color="tab:red")
            a.set_ylabel("FR")
            a.set_title("failure rate by " + ("mission" if key == "mission_id" else "parameter set"))
            a.tick_params(axis="x", rotation=60)
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, "failure_rate.png"), dpi=110)
        plt.close(fig)
        self.w("![failure rate](failure_rate.png)")
        self.w()

    def failure_section(self):
        """Why trials fail, by cause: plan failures by the outcome and TA reason in the message;
        drive failures by outcome, the TA verdict of the map where the drive ended, and whether
        the vehicle was still inside the planned corridor (cross-track <= half its width)."""
        self.w("## Why trials fail")
        self.w()
        failed = self.all[~self.all["success"]]
        if failed.empty:
            self.w("No trial failed.")
            self.w()
            return
        if "fail_ta_reason" not in failed.columns:
            self.w("These results predate failure forensics (no fail_* columns).")
            self.w()
            return

        def cause(r):
            if r["outcome"] == "plan_failed":
                msg = str(r["failure_reason"]) if isinstance(r["failure_reason"], str) else ""
                head = msg.split(":")[0].lower()
                reason = msg.split("untraversable: ")[1].split(" ")[0].split(";")[0] if "untraversable: " in msg else ""
                return f"plan: {head}" + (f" ({reason})" if reason else "")
            ta = r["fail_ta_reason"] if isinstance(r["fail_ta_reason"], str) else "?"
            where = "in corridor" if r["fail_in_corridor"] == 1 else "off corridor"
            verdict = "TA passes there" if ta == "traversable" else f"TA: {ta}"
            return f"drive: {r['outcome']}, {verdict}, {where}"

        failed = failed.assign(cause=failed.apply(cause, axis=1),
                               who=failed["straight_line"].map({1: "straight-line", 0: "MUONS"}))
        rows = []
        for (who, c), g in failed.groupby(["who", "cause"]):
            ct = g["fail_cross_track_m"].median() if g["outcome"].iloc[0] != "plan_failed" else float("nan")
            rough = g["fail_roughness"].median() if g["outcome"].iloc[0] != "plan_failed" else float("nan")
            rows.append([who, c, len(g), fmt(len(g) / len(failed), 3), fmt(ct), fmt(rough, 3),
                         ", ".join(sorted(g["mission_id"].unique())[:6])])
        rows.sort(key=lambda r: (r[0], -r[2]))
        self.table(["who", "cause", "trials", "share of failures", "median cross-track (m)", "median roughness there (m)",
                    "missions"], rows)
        drives = failed[failed["outcome"] != "plan_failed"]
        if len(drives):
            fig, ax = plt.subplots(1, len(sorted(drives["terrain"].unique())), figsize=(4 * drives["terrain"].nunique(), 4),
                                   squeeze=False)
            for a, (t, g) in zip(ax[0], drives.groupby("terrain")):
                for (outcome, who), h in g.groupby(["outcome", "who"]):
                    a.scatter(h["fail_x"], h["fail_y"], s=12, marker="o" if who == "MUONS" else "x",
                              label=f"{who}: {outcome}")
                for key in g["key"]:  # the planned paths of the failed trials, faintly
                    wp = self.paths.get(key)
                    if wp:
                        a.plot([p[0] for p in wp], [p[1] for p in wp], color="0.8", lw=0.5, zorder=0)
                a.set_title(f"{t}: where drives failed")
                a.set_aspect("equal")
                a.legend(fontsize=6)
            fig.tight_layout()
            fig.savefig(os.path.join(self.out, "failure_points.png"), dpi=110)
            plt.close(fig)
            self.w("![failure points](failure_points.png)")
            self.w()

    def realization_section(self):
        """Per terrain class and seed: the surface's missions, SR, the straight line's SR and Δx
        over the reference path, so a class reads as a distribution of surfaces."""
        if self.all["terrain_seed"].nunique() < 2 and "reference_length_m" not in self.all.columns:
            return
        self.w("## Terrain realizations")
        self.w()
        self.w("Each terrain class on each of its seeds (0: the preset's own surface). Reference: the ground truth's "
               "shortest drivable way of each mission; Δx_ref = TPL - its length, over successful MUONS trials.")
        self.w()
        rows = []
        for (t, seed), p in self.df.groupby(["terrain", "terrain_seed"]):
            b = self.base[(self.base["terrain"] == t) & (self.base["terrain_seed"] == seed)]
            ok = p[p["success"]]
            dx = ok["excess_over_reference_m"].median() if "excess_over_reference_m" in ok.columns and len(ok) else math.nan
            worst = p.groupby("mission_id")["success"].mean()
            rows.append([t, int(seed), p["mission_id"].nunique(), len(p), fmt(p["success"].mean(), 3),
                         fmt(b["success"].mean(), 3) if len(b) else "-", fmt(worst.min(), 2) if len(worst) else "-",
                         fmt(dx)])
        for t, p in self.df.groupby("terrain"):
            b = self.base[self.base["terrain"] == t]
            per_seed = p.groupby("terrain_seed")["success"].mean()
            rows.append([t, "all", p["mission_id"].nunique(), len(p), fmt(p["success"].mean(), 3) +
                         (f" (seeds {fmt(per_seed.min(), 3)}-{fmt(per_seed.max(), 3)})" if len(per_seed) > 1 else ""),
                         fmt(b["success"].mean(), 3) if len(b) else "-", "", ""])
        self.table(["terrain", "seed", "missions", "MUONS trials", "SR", "straight-line SR", "worst mission SR",
                    "median Δx_ref (m)"], rows)

    def dry_run_section(self):
        s = dry_run_summary(self.df)
        if s is None:
            return
        self.w("## Dry runs")
        self.w()
        self.w(f"{s['trials']} planned trials dry-ran their plans on a heightmap of the lidar map (the Husky, then a "
               "weaker twin, then any shifted starts and the sharpened map) before driving them, asking for another "
               f"plan (the next seed) when one failed. The first plan passed all {s['dry_runs']} dry runs in "
               f"{fmt(s['first_passed'], 3)} of them; plans per trial: "
               + ", ".join(f"{k}: {v}" for k, v in s["plans"].items())
               + f". Median dry-run time {fmt(s['dry_run_ms_median'], 0)} ms per trial (wall), median PT of all "
               f"of a trial's plans {fmt(s['pt_ms_median'], 0)} ms.")
        self.w()
        self.table(["dry runs the driven plan passed", "trials", "SR"],
                   [[k, n, fmt(sr, 3)] for k, (n, sr) in sorted(s["by_passed"].items(), reverse=True)])

    def stats_section(self):
        self.w("## Excess path length and planning time")
        self.w()
        self.w(f"dx = TPL - straight-line distance (d = {self.d:g} m), over successful trials; PT = planning time "
               "reported by the server, over every planned trial.")
        if self.outlier_mission is not None:
            self.w(f"The outlier mission (largest median dx) is **{self.outlier_mission}**: PA' leaves it out. "
                   f"The outlier set (largest median PT) is **{self.outlier_set}**: PA'' leaves it out too.")
        self.w()
        rows = []
        for name, p in self.populations().items():
            s = summary(p.loc[p["success"], "excess_m"])
            t = summary(p["pt_ms"] / 1000)
            rows.append([name, len(p), fmt(p["success"].mean(), 3)] + [fmt(s[k]) for k in ("mean", "median", "iqr", "std", "min", "max")] +
                        [fmt(t[k], 3) for k in ("mean", "median", "iqr", "std", "min", "max")])
        hdr = ["population", "trials", "SR"] + [f"dx {k} (m)" for k in ("mean", "median", "IQR", "sigma", "min", "max")] + \
              [f"PT {k} (s)" for k in ("mean", "median", "IQR", "sigma", "min", "max")]
        self.table(hdr, rows)
        for key, label in (("mission_id", "mission"), ("set", "parameter set")):
            rows = []
            for name, p in self.df.groupby(key):
                s = summary(p.loc[p["success"], "excess_m"])
                t = summary(p["pt_ms"] / 1000)
                rows.append([name] + [fmt(s[k]) for k in ("mean", "median", "iqr", "std", "min", "max")] +
                            [fmt(t[k], 3) for k in ("mean", "median", "iqr", "std", "min", "max")])
            self.table([label] + hdr[3:], rows)
        # Exponential fits with normalized histograms.
        self.w("### Exponential fits")
        self.w()
        rows = []
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.5))
        for a, (col, label, scale) in zip(ax, (("excess_m", "dx (m)", 1.0), ("pt_ms", "PT (s)", 0.001))):
            x = self.df.loc[self.df["success"], col].values * scale if col == "excess_m" else self.df[col].values * scale
            mean, ks, pv = exponential_fit(x)
            rows.append([label, len(x), fmt(mean, 3), fmt(ks, 3), fmt(pv, 3)])
            if len(x):
                a.hist(x, bins=40, density=True, alpha=0.6, color="tab:blue", label="PA")
                if not math.isnan(mean):
                    xs = np.linspace(x.min(), x.max(), 200)
                    a.plot(xs, stats.expon.pdf(xs, loc=x.min(), scale=mean), "r-", label=f"exponential, 1/lambda = {mean:.3g}")
                a.set_xlabel(label)
                a.set_ylabel("density")
                a.legend()
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, "exponential_fits.png"), dpi=110)
        plt.close(fig)
        self.table(["metric", "n", "1/lambda", "KS statistic", "KS p-value"], rows)
        self.w("![exponential fits](exponential_fits.png)")
        self.w()

    def rank_section(self):
        self.w("## Rank")
        self.w()
        self.w(f"Rank = 1 - FR - median(dx)/d - IQR(dx)/d, d = {self.d:g} m (the paper's ranking; PT is not part of it).")
        self.w()
        self.ranks = {}
        for key, label in (("set", "parameter set"), ("mission_id", "mission")):
            rows, ranks = [], {}
            for name, p in self.df.groupby(key):
                s = summary(p.loc[p["success"], "excess_m"])
                r = rank_score(1 - p["success"].mean(), s["median"], s["iqr"], self.d)
                ranks[name] = r
                rows.append([name, fmt(1 - p["success"].mean(), 3), fmt(s["median"]), fmt(s["iqr"]), fmt(r, 3)])
            self.table([label, "FR", "median dx", "IQR dx", "rank"], rows)
            valid = {k: v for k, v in ranks.items() if not math.isnan(v)}
            if valid:
                order = sorted(valid, key=valid.get)
                typical = order[len(order) // 2]
                paper = "PS3, PS13 and PS18" if key == "set" else "M13, M10 and M2"
                self.w(f"Best {label}: **{order[-1]}**, typical: **{typical}**, worst: **{order[0]}** (the paper: {paper}).")
                self.w()
            self.ranks[key] = ranks

    def correlation_section(self):
        self.w("## Spearman partial correlation")
        self.w()
        sets = []
        for name, p in self.df.groupby("set"):
            s = summary(p.loc[p["success"], "excess_m"])
            t = summary(p["pt_ms"])
            sets.append(dict(set=name, **{k: p[k].iloc[0] for k in PARAMS}, SR=p["success"].mean(),
                             dx_median=s["median"], dx_iqr=s["iqr"], pt_median=t["median"], pt_iqr=t["iqr"]))
        sdf = pd.DataFrame(sets)
        metrics = ["SR", "dx_median", "dx_iqr", "pt_median", "pt_iqr"]
        varying = [p for p in PARAMS if sdf[p].nunique() > 1] if len(sdf) else []
        if len(sdf) < len(varying) + 3:
            self.w(f"Needs more parameter sets than parameters: this campaign has {len(sdf)} sets and {len(varying)} "
                   "varying parameters, too few for a partial correlation (each set is one sample; the paper "
                   "used 20). Run a campaign with more sets (e.g. `sampled`) for this section.")
            self.w()
            return
        mat = np.full((len(varying), len(metrics)), math.nan)
        for i, p in enumerate(varying):
            controls = sdf[[q for q in varying if q != p]].values
            for j, m in enumerate(metrics):
                ok = sdf[m].notna().values
                mat[i, j] = partial_spearman(sdf[p].values[ok], sdf[m].values[ok], controls[ok])
        self.table(["parameter"] + metrics, [[p] + [fmt(v) for v in mat[i]] for i, p in enumerate(varying)])
        fig, ax = plt.subplots(figsize=(6, 4))
        im = ax.imshow(mat, cmap="RdBu_r", vmin=-1, vmax=1)
        ax.set_xticks(range(len(metrics)), metrics, rotation=30)
        ax.set_yticks(range(len(varying)), varying)
        for i in range(len(varying)):
            for j in range(len(metrics)):
                ax.text(j, i, fmt(mat[i, j]), ha="center", va="center", fontsize=8)
        fig.colorbar(im)
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, "partial_correlation.png"), dpi=110)
        plt.close(fig)
        self.w("![partial correlation](partial_correlation.png)")
        self.w()

    def heatmap_section(self):
        self.w("## Planned waypoints per mission")
        self.w()
        if not self.paths:
            self.w("No planned paths (RESULTS.csv.paths.jsonl) were found.")
            self.w()
            return
        missions = sorted(self.df["mission_id"].unique())
        if not missions:  # a campaign of straight lines only plans nothing
            self.w("No planned trials, so no planned waypoints.")
            self.w()
            return
        cols = min(5, len(missions))
        rows_n = math.ceil(len(missions) / cols)
        fig, axes = plt.subplots(rows_n, cols, figsize=(3 * cols, 2.2 * rows_n), squeeze=False)
        for ax, mid in zip(axes.flat, missions):
            p = self.df[self.df["mission_id"] == mid].iloc[0]
            xs, ys = [], []
            for key in self.df.loc[self.df["mission_id"] == mid, "key"]:
                wps = self.paths.get(key)
                if not wps or len(wps) < 2:
                    continue
                s, g = np.array(wps[0]), np.array(wps[-1])
                ex = (g - s) / np.linalg.norm(g - s)
                ey = np.array([-ex[1], ex[0]])
                for w in wps:
                    v = np.array(w) - s
                    xs.append(v @ ex)
                    ys.append(v @ ey)
            if xs:
                ax.hist2d(xs, ys, bins=[60, 24], range=[[-2, self.d + 2], [-self.d / 3, self.d / 3]], cmap="inferno")
            ax.set_title(mid, fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
        for ax in list(axes.flat)[len(missions):]:
            ax.axis("off")
        fig.suptitle("planned waypoints, start (left) to goal (right)")
        fig.tight_layout()
        fig.savefig(os.path.join(self.out, "waypoint_heatmaps.png"), dpi=110)
        plt.close(fig)
        self.w("Each panel: every planned waypoint of the mission in the start-to-goal frame (start left, goal "
               "right, straight line horizontal), over all parameter sets and repetitions.")
        self.w()
        self.w("![waypoint heatmaps](waypoint_heatmaps.png)")
        self.w()

    def paper_section(self):
        self.w("## Side by side with the paper")
        self.w()
        self.w("The paper's figures come from Unreal Engine / PhysX on its own terrains and missions, with a ROS "
               "planner measured in integer seconds; ours from DART on T1-T3 generated here. Missions share only "
               "their index, so per-mission figures are not comparable one to one.")
        self.w()
        pops = self.populations()
        rows = []
        for name, paper in PAPER_SUMMARY.items():
            p = pops.get(name)
            if p is None:
                continue
            s = summary(p.loc[p["success"], "excess_m"])
            t = summary(p["pt_ms"] / 1000)
            rows.append([name, fmt(paper["SR"], 3), fmt(p["success"].mean(), 3), fmt(paper["dx_median"], 1), fmt(s["median"]),
                         fmt(paper["dx_iqr"], 1), fmt(s["iqr"]), fmt(paper["pt_median"], 1), fmt(t["median"], 3),
                         fmt(paper["pt_iqr"], 1), fmt(t["iqr"], 3)])
        self.table(["population", "SR paper", "SR ours", "dx median paper", "ours", "dx IQR paper", "ours",
                    "PT median paper (s)", "ours (s)", "PT IQR paper (s)", "ours (s)"], rows)
        rows = []
        for name, p in self.df.groupby("set"):
            if name not in PAPER_PS:
                continue
            s = summary(p.loc[p["success"], "excess_m"])
            t = summary(p["pt_ms"] / 1000)
            pp = PAPER_PS[name]
            rows.append([name, fmt(pp[1], 1), fmt(s["median"]), fmt(pp[2], 1), fmt(s["iqr"]), fmt(pp[4], 1), fmt(t["median"], 3),
                         fmt(pp[6], 2), fmt(self.ranks.get("set", {}).get(name, math.nan), 2)])
        if rows:
            self.table(["set", "dx median paper", "ours", "dx IQR paper", "ours", "PT median paper (s)", "ours (s)",
                        "rank paper", "ours"], rows)
        rows = []
        for t in sorted(self.base["terrain"].unique()):
            b = self.base[self.base["terrain"] == t]
            rows.append([t, "0.75" if t in ("T1", "T2") else "0.5", fmt(b["success"].mean(), 3), len(b)])
        if rows:
            self.table(["terrain", "straight-line SR paper (similar terrains)", "ours", "trials"], rows)

    def write(self):
        os.makedirs(self.out, exist_ok=True)
        campaign = ", ".join(sorted(self.all["campaign"].unique()))
        self.w(f"# Campaign report: {campaign}")
        self.w()
        self.w(f"{len(self.all)} trials: {len(self.df)} planned by MUONS and {len(self.base)} straight-line baseline "
               f"drives; terrains {', '.join(sorted(self.all['terrain'].unique()))}; "
               f"{self.df['mission_id'].nunique()} missions; parameter sets {', '.join(sorted(self.df['set'].unique()))}.")
        self.w()
        self.populations()
        self.success_section()
        self.realization_section()
        self.failure_section()
        self.dry_run_section()
        self.stats_section()
        self.rank_section()
        self.correlation_section()
        self.heatmap_section()
        self.paper_section()
        with open(os.path.join(self.out, "report.md"), "w") as f:
            f.write("\n".join(self.lines) + "\n")


def load_paths(path):
    out = {}
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                try:
                    rec = json.loads(line)
                except ValueError:
                    continue  # a torn last line
                out[rec["key"]] = rec["waypoints"]
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="results CSV of muons-sim campaign")
    ap.add_argument("--out", required=True, help="directory for report.md and the figures")
    args = ap.parse_args()
    if not os.path.exists(args.results):
        sys.exit(f"muons-report: {args.results}: no such file")
    df = load(args.results)
    if df.empty:
        sys.exit(f"muons-report: {args.results}: no trials")
    Report(df, args.out, load_paths(args.results + ".paths.jsonl")).write()
    print(f"muons-report: wrote {os.path.join(args.out, 'report.md')}")


if __name__ == "__main__":
    main()
