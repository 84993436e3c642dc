#!/usr/bin/env bash
# muons-sim refuses bad options with exit status 2 and a message naming the option, and never
# falls back to a default unseen. Usage: cli_input_test.sh BUILD_DIR
set -uo pipefail
sim="$1/sim/muons-sim"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
expect() {  # expect MESSAGE ARGS...: exit status 2 and MESSAGE on stderr
  local want=$1; shift
  "$sim" "$@" --cache-dir "$work/cache" >/dev/null 2>"$work/err"
  local rc=$?
  [ "$rc" = 2 ] && grep -qF -- "$want" "$work/err" ||
    { echo "FAIL: muons-sim $*: status $rc, stderr: $(cat "$work/err"), wanted: $want"; exit 1; }
}
expect "terrain: unknown terrain preset 'T9'" missions --terrain T9
expect "--size: must be > 0 (m), got -5" missions --terrain T1 --size -5
expect "--size: must be > 0 (m), got 0" missions --terrain T1 --size 0
expect "terrain.size: no beam of the 2 scans hit the 5.0 x 5.0 m terrain" map --terrain T1 --size 5
expect "--out: no directory /nonexistent/dir to write /nonexistent/dir/x.png in" picture --terrain T1 --out /nonexistent/dir/x.png
# A mission that cannot fit is refused before the lidar scans the map.
expect "distance: does not fit inside the map with its margin" missions --terrain T1 --size 30 --distance 50
! grep -q "scanning" "$work/err" || { echo "FAIL: the map was scanned before the distance was refused"; exit 1; }
expect "--distance: must be > 0 (m), got -3" missions --terrain T1 --distance -3
expect "--distance: must be a finite number, got 'nan'" missions --terrain T1 --distance nan
expect "--seed: must be an integer in [0, 18446744073709551615], got '-1'" trial --terrain T1 --mission 1 --seed -1 --server 127.0.0.1:1
expect "--live-scans: must be 0 (no live mapping) or in [1, 1000] m" trial --terrain T2 --size 30 --distance 12 --mission 1 --live-scans 0.5 --server 127.0.0.1:1
expect "--live-scans: needs a planned trial (the straight line plans nothing)" trial --terrain T2 --size 30 --distance 12 --mission 1 --straight-line --live-scans 5 --server 127.0.0.1:1
expect "--dry-run-plans: must be in [0, 20], got 21" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans 21 --server 127.0.0.1:1
expect "--dry-run-plans: must be in [0, 20], got -1" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans -1 --server 127.0.0.1:1
expect "--dry-run-friction: must be in (0, 1]" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans 2 --dry-run-friction 1.2 --server 127.0.0.1:1
expect "--dry-run-friction: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-friction 0.5 --server 127.0.0.1:1
expect "--dry-run-offsets: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-offsets 0.02 --server 127.0.0.1:1
expect "--dry-run-min-progress: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-min-progress 1 --server 127.0.0.1:1
expect "--dry-run-min-progress: must be in [0, 3) m" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans 2 --dry-run-min-progress 3 --server 127.0.0.1:1
expect "--dry-run-sharpen: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-sharpen 1 --server 127.0.0.1:1
expect "--dry-run-sharpen: must be in [0, 2]" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans 2 --dry-run-sharpen 3 --server 127.0.0.1:1
expect "--dry-run-every-drive: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-every-drive --server 127.0.0.1:1
expect "--dry-run-cautious-margin: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-cautious-margin 0.8 --server 127.0.0.1:1
expect "--dry-run-cautious-margin: must be in (0, 1]" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans 2 --dry-run-cautious-margin 1.3 --server 127.0.0.1:1
expect "--dry-run-hole-fill: needs --dry-run-plans >= 1 (there are no dry runs)" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-hole-fill lowest --server 127.0.0.1:1
expect "--dry-run-hole-fill: must be mean or lowest" trial --terrain T2 --size 30 --distance 12 --mission 1 --dry-run-plans 2 --dry-run-hole-fill low --server 127.0.0.1:1
expect "--dry-run-sharpen: needs --on-map" drive --terrain T2 --size 30 --paths-file /dev/null --dry-run-sharpen 1
expect "--dry-run-hole-fill: needs --on-map" drive --terrain T2 --size 30 --paths-file /dev/null --dry-run-hole-fill lowest
expect "--speed-scale: must be in [0.5, 2]" drive --terrain T2 --size 30 --paths-file /dev/null --speed-scale 3
expect "--speed-scale: only the drive command takes it" trial --terrain T2 --size 30 --distance 12 --mission 1 --speed-scale 1.01 --server 127.0.0.1:1
expect "--paths-file: only the drive command takes it" picture --terrain T2 --size 30 --paths-file /dev/null
expect "--dry-run-hole-fill: must be mean or lowest" drive --terrain T2 --size 30 --paths-file /dev/null --on-map --dry-run-hole-fill min
expect "--drive-recoveries: must be in [0, 10], got 11" trial --terrain T2 --size 30 --distance 12 --mission 1 --drive-recoveries 11 --server 127.0.0.1:1
expect "--drive-recoveries: must be in [0, 10], got -1" drive --terrain T2 --size 30 --paths-file /dev/null --drive-recoveries -1
expect "--birrt-focus: must be in [0, 1000000], got -1" trial --terrain T2 --size 30 --distance 12 --mission 1 --birrt-focus -1 --server 127.0.0.1:1
expect "--slide-per-roll: must be at most 20" trial --terrain T2 --size 30 --distance 12 --mission 1 --slide-per-roll 25 --server 127.0.0.1:1
expect "--slide-per-roll: must be a finite number >= 0" trial --terrain T2 --size 30 --distance 12 --mission 1 --slide-per-roll -1 --server 127.0.0.1:1
expect "--roll-limit: overrides a field of the server's profile: give --vehicle NAME|FILE too" trial --terrain T2 --size 30 --distance 12 --mission 1 --roll-limit 0.3 --server 127.0.0.1:1
expect "--no-capability-search: needs --vehicle NAME|FILE" trial --terrain T2 --size 30 --distance 12 --mission 1 --no-capability-search --server 127.0.0.1:1
expect "--measured-margin: with --vehicle the vehicle is the server's profile 'husky'" trial --terrain T2 --size 30 --distance 12 --mission 1 --vehicle husky --measured-margin 0.9 --server 127.0.0.1:1
expect "--truth-out: must end in .pcd, .ply or .xyz, got 'truth.txt'" map --terrain T2 --size 30 --truth-out truth.txt
expect "--truth-out: only the map command writes the ground truth" missions --terrain T2 --size 30 --truth-out truth.pcd
expect "--truth-out: no directory $work/none to write $work/none/truth.pcd in" map --terrain T2 --size 30 --truth-out "$work/none/truth.pcd"
# ... and given a path it can write, one point per cell of the 30 m terrain's 0.1 m grid.
"$sim" map --terrain T2 --size 30 --cache-dir "$work/cache" --truth-out "$work/truth.pcd" >/dev/null 2>"$work/err" &&
  grep -aq "^POINTS 90601$" "$work/truth.pcd" && grep -q "wrote the ground truth (90601 points)" "$work/err" ||
  { echo "FAIL: map --truth-out: $(cat "$work/err")"; exit 1; }
expect "--jobs: must be in [1, 64]" campaign "$(dirname "$0")/../../sim/campaigns/small.json" --jobs 0
echo "1 passed, 0 failed"
