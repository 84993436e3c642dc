#!/usr/bin/env python3
"""Checks that a calibration run with stall recoveries drove the same as one without, up to
each drive's first stall: usage same_to_first_stall.py WITHOUT.csv WITH.csv (same surfaces and
missions). A drive that did not stall must match in outcome and length; one that stalled
without recoveries must have backed out (or stalled) with them."""
import sys

import pandas as pd

old, new = pd.read_csv(sys.argv[1]), pd.read_csv(sys.argv[2])
m = old.merge(new, on=['terrain_seed', 'mission'], suffixes=('_o', '_n'))
stalled = (m.outcome_o == 'stuck') & ((m.recoveries > 0) | (m.outcome_n == 'stuck'))
unstalled = (m.outcome_o != 'stuck') & (m.outcome_o == m.outcome_n) & (m.recoveries == 0) & \
            ((m.tpl_m_o - m.tpl_m_n).abs() < 1e-9)
same = stalled | unstalled
print(f'{len(m)} paired drives, {same.sum()} the same up to the first stall; '
      f'SR {(m.outcome_o == "success").mean():.3f} without recoveries, {(m.outcome_n == "success").mean():.3f} with')
if not same.all():
    print(m[~same][['terrain_seed', 'mission', 'outcome_o', 'outcome_n', 'recoveries', 'tpl_m_o', 'tpl_m_n']].to_string())
    sys.exit(1)
