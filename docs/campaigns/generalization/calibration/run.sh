#!/usr/bin/env bash
# Terrain calibration on train seeds: straight-line SR of 30 joined missions per seed for one
# class at scales of its layers' G (one for both, or base and patches).
# Usage: run.sh T2 1.25 [SEEDS [SHARPNESS [OFFSET [SCALE [RECOVERIES]]]]] | run.sh T3 1.0,1.3 [SEEDS ...]
# (SEEDS: JSON list, default [0, 1, 2, 3]; SHARPNESS, OFFSET and SCALE: the roughness mask's
# steepness, offset and wavelength scale, 0 for the preset's; RECOVERIES: the drive backs out
# of that many stalls, as the study's trial does since 2026-12-25; default 0, the paper's). Writes calib-T2-1.25.json and its CSV here (no server is needed: a baseline
# plans nothing).
set -euo pipefail
cd "$(dirname "$0")"
t=$1 scale=$2 seeds=${3:-[0, 1, 2, 3]} sharpness=${4:-0} offset=${5:-0} mask_scale=${6:-0} recoveries=${7:-0}
name="calib-$t-$scale${3:+-$(echo "$3" | tr -d '[] ' | tr , _)}${4:+-k$4}${5:+-o$5}${6:+-w$6}${7:+-r$7}"
cat >"$name.json" <<JSON
{"name": "$name", "split": "train", "terrains": ["$t"], "terrain_seeds": $seeds, "missions_per_terrain": 30,
 "mission_separation_m": 5.0, "straight_line_baseline": true, "repetitions": 1, "seed": 2027, "terrain_g_scales": [$scale], "terrain_mask_sharpness": $sharpness,
 "terrain_mask_offset": $offset, "terrain_mask_scale": $mask_scale, "drive_recoveries": $recoveries}
JSON
../../../../build/sim/muons-sim campaign "$name.json" --results "$name.csv" --jobs 2 --cache-dir "${MUONS_SIM_CACHE:-/work/run/cache}" --quiet
/usr/bin/python3 - "$name.csv" <<'PY'
import sys, pandas as pd
d = pd.read_csv(sys.argv[1]); d["ok"] = d.outcome == "success"
per = d.groupby("terrain_seed").ok.mean()
print(f"{sys.argv[1]}: straight-line SR {d.ok.mean():.3f} over {len(d)} ({', '.join(f'{v:.2f}' for v in per)})")
if "recoveries" in d and (d.recoveries > 0).any():  # the same drives up to their first stall
    paper = d.ok & (d.recoveries == 0)
    print(f"  as the paper's trial (the first stall ends it): {paper.mean():.3f}; {int((d.recoveries > 0).sum())} drives backed out of a stall")
PY
