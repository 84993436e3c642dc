#!/usr/bin/python3
"""Tests of the campaign report's statistics against independent references, and of the whole
report on a real campaign's results.

Usage: report_test.py [RESULTS.csv]   (the end-to-end test runs when a results file is given)"""
import math
import os
import shutil
import sys
import tempfile
import unittest

import numpy as np
from scipy import stats

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "sim", "report"))
import muons_report as mr  # noqa: E402

RESULTS = sys.argv.pop(1) if len(sys.argv) > 1 else None


class Statistics(unittest.TestCase):
    def test_summary_matches_numpy_and_scipy(self):
        x = np.array([3.0, 1.0, 4.0, 1.0, 5.0, 9.0, 2.0, 6.0])
        s = mr.summary(x)
        self.assertAlmostEqual(s["mean"], 31 / 8)
        self.assertAlmostEqual(s["median"], 3.5)
        self.assertAlmostEqual(s["iqr"], stats.iqr(x))
        self.assertAlmostEqual(s["std"], np.std(x, ddof=1))
        self.assertEqual((s["min"], s["max"]), (1.0, 9.0))

    def test_rank_by_hand(self):
        # FR 0.02, median dx 3.0 m, IQR 5.9 m over d = 35 m: 1 - 0.02 - 3/35 - 5.9/35
        self.assertAlmostEqual(mr.rank_score(0.02, 3.0, 5.9, 35.0), 0.98 - 8.9 / 35)
        # The paper's PS3 (SR 0.979, median 3.0, IQR 5.9) ranks 0.72.
        self.assertAlmostEqual(mr.rank_score(1 - 0.979, 3.0, 5.9, 35.0), 0.72, places=2)

    def test_partial_spearman_by_hand_and_by_precision_matrix(self):
        # Without controls it is Spearman's rho.
        x, y = np.array([1, 2, 3, 4, 5.0]), np.array([2, 1, 4, 3, 5.0])
        self.assertAlmostEqual(mr.partial_spearman(x, y, np.empty((5, 0))), stats.spearmanr(x, y).correlation)
        # With controls: against the precision-matrix formula r_xy.z = -P_xy / sqrt(P_xx P_yy) on the ranks.
        rng = np.random.default_rng(4)
        z = rng.normal(size=(40, 2))
        x = z[:, 0] + 0.5 * rng.normal(size=40)
        y = z[:, 0] - z[:, 1] + 0.5 * rng.normal(size=40) + 0.3 * x
        ranks = np.column_stack([stats.rankdata(v) for v in (x, y, z[:, 0], z[:, 1])])
        P = np.linalg.inv(np.corrcoef(ranks.T))
        want = -P[0, 1] / math.sqrt(P[0, 0] * P[1, 1])
        self.assertAlmostEqual(mr.partial_spearman(x, y, z), want, places=10)
        # A hand case: y depends on x only through z, so the partial correlation vanishes.
        zz = np.arange(10.0)
        xx = zz.copy()
        yy = zz ** 2
        self.assertTrue(math.isnan(mr.partial_spearman(xx, yy, zz.reshape(-1, 1))))

    def test_exponential_fit_recovers_the_rate(self):
        x = stats.expon.rvs(loc=0, scale=7.0, size=20000, random_state=1)
        mean, ks, p = mr.exponential_fit(x)
        self.assertAlmostEqual(mean, x.mean() - x.min(), places=6)
        self.assertAlmostEqual(mean, 7.0, delta=0.2)
        self.assertLess(ks, 0.02)

    def test_dry_run_summary_by_hand(self):
        import pandas as pd
        df = pd.DataFrame({"outcome": ["success", "stuck", "success", "success", "success"],
                           "plans": [1, 3, 2, 3, 1], "driven_plan": [1, 1, 2, 3, 1],
                           "dry_runs_passed": [2, 1, 2, 0, 2], "dry_run_wall_ms": [10, 30, 20, 30, 10],
                           "pt_ms": [1, 3, 2, 3, 1]})
        df["success"] = df["outcome"] == "success"
        s = mr.dry_run_summary(df)
        self.assertEqual(s["trials"], 5)
        self.assertEqual(s["plans"], {1: 2, 2: 1, 3: 2})
        self.assertAlmostEqual(s["first_passed"], 2 / 5)
        self.assertEqual(s["dry_runs"], 2)
        six = mr.dry_run_summary(df.assign(dry_runs_passed=[6, 1, 6, 0, 5]))  # with two start offsets
        self.assertEqual(six["dry_runs"], 6)
        self.assertAlmostEqual(six["first_passed"], 1 / 5)
        self.assertEqual(s["by_passed"], {2: (3, 1.0), 1: (1, 0.0), 0: (1, 1.0)})
        self.assertEqual(s["dry_run_ms_median"], 20)
        self.assertIsNone(mr.dry_run_summary(df.assign(dry_runs_passed=float("nan"))))
        self.assertIsNone(mr.dry_run_summary(df.drop(columns=["dry_runs_passed"])))


@unittest.skipIf(RESULTS is None, "no results file given")
class WholeReport(unittest.TestCase):
    def test_every_section(self):
        out = tempfile.mkdtemp(prefix="muons-report-")
        try:
            df = mr.load(RESULTS)
            mr.Report(df, out, mr.load_paths(RESULTS + ".paths.jsonl")).write()
            text = open(os.path.join(out, "report.md")).read()
            for section in ("## Success rate", "## Excess path length and planning time", "### Exponential fits",
                            "## Rank", "## Spearman partial correlation", "## Planned waypoints per mission",
                            "## Side by side with the paper", "straight-line SR"):
                self.assertIn(section, text)
            for fig in ("failure_rate.png", "exponential_fits.png", "waypoint_heatmaps.png"):
                self.assertTrue(os.path.getsize(os.path.join(out, fig)) > 1000, fig)
        finally:
            shutil.rmtree(out, ignore_errors=True)

    def test_a_campaign_of_straight_lines_only(self):
        out = tempfile.mkdtemp(prefix="muons-report-")
        try:
            df = mr.load(RESULTS)
            lines = df[df["straight_line"] == 1].copy()
            self.assertGreater(len(lines), 0)
            mr.Report(lines, out, mr.load_paths(RESULTS + ".paths.jsonl")).write()
            text = open(os.path.join(out, "report.md")).read()
            self.assertIn("No planned trials, so no planned waypoints.", text)
            self.assertIn("straight-line SR", text)
        finally:
            shutil.rmtree(out, ignore_errors=True)

    def test_forgiven_starts_count_as_failures_without_the_option(self):
        out = tempfile.mkdtemp(prefix="muons-report-")
        try:
            df = mr.load(RESULTS)
            planned = df[df["straight_line"] == 0]
            ok = planned[planned["success"]].index[:3]
            df["start_forgiven"] = 0
            df.loc[ok, "start_forgiven"] = 1
            mr.Report(df, out, {}).write()
            text = open(os.path.join(out, "report.md")).read()
            self.assertIn("SR without forgiving them", text)
            line = [l for l in text.splitlines() if l.startswith("| all |")][0].split("|")
            n = len(planned)
            self.assertEqual(line[7].strip(), f"{3 / n:.3f}")
            self.assertEqual(line[8].strip(), f"{(planned['success'].sum() - 3) / n:.3f}")
        finally:
            shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    unittest.main(verbosity=2)
