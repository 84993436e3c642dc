#!/usr/bin/env python3
"""Runs chosen trials of a screen's CSV again as `muons-sim trial`, with extra flags.

A procedure that can only change some trials (e.g. the replans after a failed dry run) is
screened on just those: the rows picked by --where, each run again with the campaign's own
request (terrain, seed, mission, set, planner seed; a straight-line row as the baseline's
trial) and the trial's flags, the JSON records
appended to --out (resumed: keys already there are skipped). Parallel with --jobs.
"""
import argparse, json, os, subprocess, sys
from concurrent.futures import ThreadPoolExecutor

import pandas as pd


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('csv')
    ap.add_argument('--where', required=True, help='a pandas query picking the rows, e.g. "plans >= 2"')
    ap.add_argument('--flags', required=True, help="the campaign's trial flags, e.g. '--vehicle husky --dry-run-plans 3'")
    ap.add_argument('--out', required=True, help='JSON lines, one record per trial (appended, resumed)')
    ap.add_argument('--muons-sim', default='build/sim/muons-sim')
    ap.add_argument('--missions', type=int, default=30)
    ap.add_argument('--separation', type=float, default=5)
    ap.add_argument('--jobs', type=int, default=2)
    ap.add_argument('--sample', type=int, default=0, help='only this many of the rows picked (seeded: random_state 1)')
    a = ap.parse_args()
    rows = pd.read_csv(a.csv).query(a.where)
    if a.sample:
        rows = rows.sample(n=min(a.sample, len(rows)), random_state=1)
    done = set()
    if os.path.exists(a.out):
        done = {json.loads(l)['key'] for l in open(a.out) if l.strip()}
    todo = [r for _, r in rows.iterrows() if r.key not in done]
    print(f'{len(rows)} trials picked, {len(todo)} to run', file=sys.stderr)

    def run(r):
        # A straight-line row is the baseline's trial: no parameter set, no planner seed.
        trial = ['--straight-line'] if int(r.straight_line) else ['--params', r.set, '--seed', str(int(r.seed))]
        cmd = [a.muons_sim, 'trial', '--terrain', r.terrain, '--terrain-seed', str(int(r.terrain_seed)),
               '--missions', str(a.missions), '--separation', str(a.separation), '--mission', str(int(r.mission)),
               '--json'] + trial + a.flags.split()
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode not in (0, 1):
            raise RuntimeError(f'{r.key}: {" ".join(cmd)}\n{p.stderr}')
        rec = json.loads(p.stdout.strip().splitlines()[-1])
        rec['key'] = r.key
        return rec

    with ThreadPoolExecutor(a.jobs) as ex, open(a.out, 'a') as out:
        for n, rec in enumerate(ex.map(run, todo), 1):
            out.write(json.dumps(rec) + '\n')
            out.flush()
            print(f'{n}/{len(todo)} {rec["key"]} {rec["outcome"]}', file=sys.stderr)


if __name__ == '__main__':
    main()
