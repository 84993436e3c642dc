#!/usr/bin/env python3
"""Puts trials run again (replay_trials.py's JSON lines) into their campaign's rows.

Writes a results CSV: every row of RESULTS.csv, those run again with the replay's outcome,
lengths, times, plan counts, failure forensics and stall recoveries in place of their own (a
CSV from before the `recoveries` column gets it, 0 where not run again). The output is what
the campaign would have written with the replays' flags wherever the procedure can change a
trial only in the rows run again; criteria.py and the report read it as any results file.
Usage: replay_merge.py RESULTS.csv OUT.csv REPLAYED.jsonl [REPLAYED2.jsonl ...] [--campaign NAME]
(--campaign: the campaign column of every row, as the campaign file with the replays' flags names it)
"""
import argparse, json, sys

import pandas as pd

# Trial JSON field -> results column (docs/CAMPAIGNS.md).
FIELDS = {'outcome': 'outcome', 'failure_reason': 'failure_reason', 'tpl_m': 'tpl_m', 'excess_m': 'excess_m',
          'excess_over_reference_m': 'excess_over_reference_m', 'drive_time_s': 'drive_time_s',
          'max_cross_track_m': 'max_cross_track_m', 'plans': 'plans', 'driven_plan': 'driven_plan',
          'dry_runs_passed': 'dry_runs_passed', 'pt_ms': 'pt_ms', 'plan_outcome': 'plan_outcome',
          'planned_length_m': 'planned_length_m', 'plan_wall_ms': 'plan_wall_ms', 'drive_wall_ms': 'drive_wall_ms',
          'dry_run_wall_ms': 'dry_run_wall_ms', 'recoveries': 'recoveries'}
FAILURE = {'x': 'fail_x', 'y': 'fail_y', 'ta_reason': 'fail_ta_reason', 'roll': 'fail_roll', 'pitch': 'fail_pitch',
           'roughness': 'fail_roughness', 'cross_track_m': 'fail_cross_track_m', 'in_corridor': 'fail_in_corridor'}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('results')
    ap.add_argument('out')
    ap.add_argument('replayed', nargs='+')
    ap.add_argument('--campaign')
    a = ap.parse_args()
    d = pd.read_csv(a.results, dtype=str, keep_default_na=False).set_index('key')
    if a.campaign:
        d['campaign'] = a.campaign
    if 'recoveries' not in d.columns:
        d['recoveries'] = '0'
    replaced = 0
    for path in a.replayed:
        for line in open(path):
            if not line.strip():
                continue
            rec = json.loads(line)
            key = rec['key']
            if key not in d.index:
                sys.exit(f'{path}: {key} is not a row of {a.results}')
            for field, column in FIELDS.items():
                if field in rec:
                    v = rec[field]
                    d.at[key, column] = str(v) if not isinstance(v, bool) else str(int(v))
            f = rec.get('failure')
            for field, column in FAILURE.items():
                v = f.get(field) if f else None
                d.at[key, column] = '' if v is None else (str(int(v)) if isinstance(v, bool) else str(v))
            replaced += 1
    d.reset_index().to_csv(a.out, index=False)
    print(f'{a.out}: {len(d)} rows, {replaced} from replays', file=sys.stderr)


if __name__ == '__main__':
    main()
