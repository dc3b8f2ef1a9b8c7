#!/usr/bin/env bash
# The inverse on a real model: elastoss against SciPy's basinhopping + L-BFGS-B, same network,
# same goals, one thread each, in one run. Prints one JSON line per solver.
#   scripts/compare_solve.sh MODEL.json [GOALS=200] [SEED=1]
set -euo pipefail
model=$1; goals=${2:-200}; seed=${3:-1}
cd "$(dirname "$0")/.."
cargo build --release --quiet --example solve_goals
bin=${CARGO_TARGET_DIR:-target}/release/examples/solve_goals
dir=$(mktemp -d)
"$bin" goals "$model" "$goals" "$seed" "$dir/goals.json"
"$bin" solve "$model" "$dir/goals.json" 1e-9
python3 scripts/compare_scipy_solve.py "$model" "$dir/goals.json" 2>/dev/null | python3 -c '
import json, sys
d = json.load(sys.stdin)
print(json.dumps({k: d[k] for k in d if not isinstance(d[k], list)}))'
# The same early stop as elastoss (once the miss is below 1e-9 m), through basinhopping's callback.
python3 scripts/compare_scipy_solve.py "$model" "$dir/goals.json" --miss-tol 1e-9 2>/dev/null | python3 -c '
import json, sys
d = json.load(sys.stdin)
print(json.dumps({k: d[k] for k in d if not isinstance(d[k], list)}))'
rm -rf "$dir"
