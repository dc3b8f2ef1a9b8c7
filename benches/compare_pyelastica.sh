#!/usr/bin/env bash
# Times one paper throw in PyElastica and in elastoss in the same run, and prints the ratio.
#   pip install pyelastica==1.0.0 scipy && benches/compare_pyelastica.sh
set -euo pipefail
cd "$(dirname "$0")/.."
py=$(python3 benches/pyelastica_throw.py --repeats 5 2>/dev/null | tail -n 1)
cargo bench --bench throw -- --warm-up-time 2 --measurement-time 8 >/dev/null 2>&1
dir=${CARGO_TARGET_DIR:-target}/criterion/paper_throw
python3 - "$py" "$dir" <<'PY'
import json, sys
py = json.loads(sys.argv[1])
est = lambda name: json.load(open(f"{sys.argv[2]}/{name}/new/estimates.json"))["median"]["point_estimate"] / 1e9
ours = est("to_release_4200_steps")
full = est("to_end_8000_steps")
print(json.dumps({
    "pyelastica_median_s": py["median_s"],
    "elastoss_to_release_s": ours,
    "elastoss_to_end_s": full,
    "speedup": py["median_s"] / ours,
    "pyelastica_landing": py["landing"],
}, indent=2))
PY
