#!/usr/bin/env bash
# Times the paper throw in PyElastica and in elastoss in the same run, alone and batched
# (lanes across throws, as the dataset and evaluate throw), and a dataset on one thread (a
# symmetric 4-level grid: 4096 rows, a quarter of them thrown, the others mirrored), and
# prints the ratios per throw and per step.
#   pip install pyelastica==1.0.0 scipy && benches/compare_pyelastica.sh
set -euo pipefail
cd "$(dirname "$0")/.."
py=$(python3 benches/pyelastica_throw.py --repeats 5 2>/dev/null | tail -n 1)
dir=${CARGO_TARGET_DIR:-target}/criterion/paper_throw
rm -rf "$dir"
cargo bench --bench throw -- --warm-up-time 2 --measurement-time 8 >/dev/null 2>&1
cargo build --release --quiet
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
/usr/bin/time -f "%e %U %S" -o "$scratch/time" ${CARGO_TARGET_DIR:-target}/release/elastoss \
    dataset --levels 0.5,0.1,-0.1,-0.5 --threads 1 --out "$scratch/d.csv" >/dev/null 2>&1
python3 - "$py" "$dir" "$(cat "$scratch/time")" <<'PY'
import glob, json, os, re, sys
py = json.loads(sys.argv[1])
root = sys.argv[2]
wall, user, system = map(float, sys.argv[3].split())
rows, steps = 4096, 8000
est = lambda name: json.load(open(f"{root}/{name}/new/estimates.json"))["median"]["point_estimate"] / 1e9
def batch(steps):
    (path,) = glob.glob(f"{root}/batch_of_*_{steps}")
    name = os.path.basename(path)
    size, kernel = re.match(r"batch_of_(\d+)_(.+)_" + steps, name).groups()
    return est(name) / int(size), int(size), kernel
single = est("to_release_4200_steps")
single_end = est("to_end_8000_steps")
batched, size, kernel = batch("to_release_4200_steps")
batched_end, _, _ = batch("to_end_8000_steps")
py_s = py["median_s"]
print(json.dumps({
    "step_kernel": kernel,
    "batch_throws": size,
    "pyelastica_to_release_s": py_s,
    "pyelastica_us_per_step": 1e6 * py_s / 4200,
    "single_to_release_s": single,
    "single_to_end_s": single_end,
    "single_us_per_step": 1e6 * single / 4200,
    "batched_to_release_s_per_throw": batched,
    "batched_to_end_s_per_throw": batched_end,
    "batched_us_per_step": 1e6 * batched / 4200,
    "speedup_single": py_s / single,
    "speedup_batched": py_s / batched,
    "dataset_rows": rows,
    "dataset_throws": rows // 4,
    "dataset_one_thread_s": wall,
    "dataset_us_per_row_step": 1e6 * (user + system) / (rows * steps),
    "dataset_speedup_per_core": (py_s / 4200) / ((user + system) / (rows * steps)),
    "pyelastica_landing": py["landing"],
}, indent=2))
PY
