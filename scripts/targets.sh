#!/bin/bash
# The "Targets anywhere" figures of the README: Table 2 at two heights and for still and
# moving ground targets through the release model, and 1000 random boxes, on the paper arm
# with the shipped models. Usage: scripts/targets.sh PAPER.csv [OUT_DIR]
# (PAPER.csv: `elastoss dataset --scenario paper --out PAPER.csv`).
set -euo pipefail
data=${1:?usage: scripts/targets.sh PAPER.csv [OUT_DIR]}
out=${2:-targets-figures}
bin=${ELASTOSS:-elastoss}
mkdir -p "$out"
run() {
    local name=$1
    shift
    "$bin" evaluate --data "$data" --refine --threads 2 --json "$@" >"$out/$name.json"
}
run height-1.3 --target-height -1.3 --goals 1502
run height-1.1 --target-height -1.1 --goals 1502
run still --target-speed 0 --goals 1502
run moving-0.5 --target-speed 0.5 --goals 1502
run boxes --boxes 1000 --box-size 0.14 --box-wall 0.1
python3 - "$out" <<'PY'
import json, sys
out = sys.argv[1]
for name in ["height-1.3", "height-1.1", "still", "moving-0.5"]:
    j = json.load(open(f"{out}/{name}.json"))
    o, r = j["open_loop_categories"]["all"], j["categories"]["all"]
    print(f"{name:11} d {j['d_m']:.4f} m  open loop mean {o['mean_percent']:.4f} % max "
          f"{o['max_percent']:.4f} %  refined max {r['max_percent']:.4f} %")
b = json.load(open(f"{out}/boxes.json"))
print(f"boxes       {b['boxes']}: open loop {b['open_loop_hits']} hits {b['open_loop_misses']}, "
      f"refined {b['hits']} hits {b['misses']}, median {b['refine_throws_median']} throws, "
      f"clearance min {b['clearance_mm_min']:.1f} mm median {b['clearance_mm_median']:.1f} mm")
PY
