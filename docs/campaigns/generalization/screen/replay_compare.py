#!/usr/bin/env python3
"""Pairs trials run again (replay_trials.py's JSON lines) with their screen's rows.

Every row of the pair's CSVs not run again is taken as it is (the procedure cannot change
it); the replayed ones replace theirs. Prints SR by class for both, trials better and worse,
the failures, how often the driven plan was cautious, and PT and dry-run time per replayed
trial.
"""
import json, sys

import pandas as pd


def main():
    if len(sys.argv) < 3 or len(sys.argv) % 2 == 0:
        sys.exit('usage: replay_compare.py PAIR.csv REPLAYED.jsonl [PAIR2.csv REPLAYED2.jsonl ...]')
    pairs, cands = [], []
    for csv, jl in zip(sys.argv[1::2], sys.argv[2::2]):
        d = pd.read_csv(csv).set_index('key')
        rec = pd.DataFrame([json.loads(l) for l in open(jl) if l.strip()]).set_index('key')
        c = d.copy()
        for col in ('outcome', 'plans', 'driven_plan', 'dry_runs_passed', 'pt_ms', 'dry_run_wall_ms', 'plan_outcome'):
            c.loc[rec.index, col] = rec[col]
        c['replayed'] = c.index.isin(rec.index)
        c['driven_cautious'] = False
        c.loc[rec.index, 'driven_cautious'] = rec['driven_cautious'].astype(bool)
        d['replayed'] = c['replayed']
        pairs.append(d)
        cands.append(c)
    d, c = pd.concat(pairs), pd.concat(cands)
    ok_d, ok_c = d.outcome == 'success', c.outcome == 'success'
    print(f'{len(d)} paired trials, {int(c.replayed.sum())} run again')
    for name, t, ok in (('pair', d, ok_d), ('candidate', c, ok_c)):
        by = ok.groupby(t.terrain).mean().round(3).to_dict()
        fails = t.outcome[~ok].value_counts().to_dict()
        print(f'{name:10s} SR {ok.mean():.3f} {by} failures {fails}')
    print(f'better {int((ok_c & ~ok_d).sum())}, worse {int((~ok_c & ok_d).sum())}')
    r = c[c.replayed]
    dr = d[d.replayed]
    print(f'replayed: driven plan cautious {int(r.driven_cautious.sum())} of {len(r)}; '
          f'success when cautious {ok_c[c.replayed & c.driven_cautious].mean():.3f}, '
          f'otherwise {ok_c[c.replayed & ~c.driven_cautious].mean():.3f}')
    print(f'replayed: median PT {r.pt_ms.median():.0f} ms against {dr.pt_ms.median():.0f} ms, '
          f'dry runs {r.dry_run_wall_ms.median() / 1000:.1f} s against {dr.dry_run_wall_ms.median() / 1000:.1f} s; '
          f'all 12 passed {int((r.dry_runs_passed == 12).sum())} against {int((dr.dry_runs_passed == 12).sum())}')
    for k in c.index[ok_c != ok_d]:
        print(f'  {k}: {d.outcome[k]} -> {c.outcome[k]} (plan {int(c.driven_plan[k])}, '
              f'cautious {bool(c.driven_cautious[k])}, passed {int(c.dry_runs_passed[k])} against {int(d.dry_runs_passed[k])})')


if __name__ == '__main__':
    main()
