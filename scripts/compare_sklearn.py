#!/usr/bin/env python3
"""Train scikit-learn's MLPRegressor on a dataset CSV as the paper did, for comparison.

Reads the dataset (header tau_ru_a1..tau_ru_b3, tau_a1..tau_b3, landing_x, landing_y,
landing_z, then any columns), takes the train/test rows from a split JSON written by the Rust
side (`elastoss::model::write_split_json`, {"train": [...], "test": [...]}) or makes its own
90/10 split from --seed, trains MLPRegressor with the same architecture and optimiser as the
Rust model (12 -> hidden -> 3, adam, lr 1e-3, batch 64, early stopping on 10 % of the training
rows with the same patience, best weights restored), and prints one JSON object on stdout:
epochs, seconds, seconds_per_epoch, test_mean_mm, test_max_mm.

Inputs and outputs are z-scored on the training rows, like the Rust model; a constant output
column (landing_z, the ground height) is left out of the fit and predicted as its constant, since
scikit-learn's R^2 validation score is undefined on it. alpha (L2 penalty) is 0 by default
because the Rust model has none; pass --alpha 1e-4 for scikit-learn's default.

usage: compare_sklearn.py DATA.csv (--split SPLIT.json | --seed S) [--units 64]
       [--activation relu|tanh|logistic] [--max-epochs 2500] [--patience 100] [--alpha 0]
       compare_sklearn.py DATA.csv --elastoss BIN --seeds 1,2,3 [same options]

The second form is the whole comparison in one run: for each seed, `BIN train` (which writes
the split of that seed with --split-out), then scikit-learn on the same split; it prints one
JSON line per run and a summary line with the means and the per-epoch speed ratio. BLAS is
held to one thread (as elastoss trains on one), which also makes scikit-learn's result
reproducible: its result for a seed changes with the BLAS thread count.
"""
import os

# Before numpy loads BLAS: one thread, see the docstring.
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np
from sklearn.neural_network import MLPRegressor

INPUTS = [f"tau_ru_{n}" for n in ("a1", "a2", "a3", "b1", "b2", "b3")] + [
    f"tau_{n}" for n in ("a1", "a2", "a3", "b1", "b2", "b3")
]
OUTPUTS = ["landing_x", "landing_y", "landing_z"]


def load(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    missing = [c for c in INPUTS + OUTPUTS if c not in header]
    if missing:
        sys.exit(f"{path}: missing columns {missing}")
    cols = [header.index(c) for c in INPUTS + OUTPUTS]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=cols, ndmin=2)
    return data[:, :12], data[:, 12:]


def split(n, args):
    if args.split:
        with open(args.split) as f:
            s = json.load(f)
        test = np.asarray(s["test"], dtype=int)
        if "train" in s:
            train = np.asarray(s["train"], dtype=int)
        else:
            mask = np.ones(n, dtype=bool)
            mask[test] = False
            train = np.nonzero(mask)[0]
        if s.get("rows", n) != n:
            sys.exit(f"{args.split}: split is for {s['rows']} rows, data has {n}")
        return train, test
    rng = np.random.default_rng(args.seed)
    perm = rng.permutation(n)
    n_test = int(round(n * 0.1))
    return perm[n_test:], perm[:n_test]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("data")
    ap.add_argument("--split")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--units", type=int, default=64)
    ap.add_argument("--activation", default="relu")
    ap.add_argument("--max-epochs", type=int, default=2500)
    ap.add_argument("--patience", type=int, default=100)
    ap.add_argument("--alpha", type=float, default=0.0)
    ap.add_argument("--elastoss", help="the elastoss binary: run both trainers per seed")
    ap.add_argument("--seeds", default="1", help="comma-separated seeds for --elastoss")
    args = ap.parse_args()
    if args.elastoss:
        compare(args)
    else:
        print(json.dumps(fit_sklearn(args)))


def compare(args):
    """Both trainers on the split of each seed, one after the other, then the means."""
    x, y = load(args.data)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in [int(s) for s in args.seeds.split(",")]:
            split_path = os.path.join(tmp, f"split{seed}.json")
            cmd = [args.elastoss, "train", "--data", args.data, "--out",
                   os.path.join(tmp, f"model{seed}.json"), "--seed", str(seed),
                   "--units", str(args.units), "--activation",
                   {"logistic": "sigmoid"}.get(args.activation, args.activation),
                   "--max-epochs", str(args.max_epochs), "--patience", str(args.patience),
                   "--split-out", split_path, "--json"]
            cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            ours = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                             text=True).stdout)
            cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            # CPU time of the whole `train` process (reading the CSV and the test errors
            # included, under a second), less sensitive than wall time to other jobs' load.
            cpu = (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)
            ours = {"tool": "elastoss", "seed": seed, **ours,
                    "cpu_seconds_per_epoch": cpu / ours["epochs"]}
            print(json.dumps(ours), flush=True)
            args.split, args.seed = split_path, seed
            theirs = fit_sklearn(args, (x, y))
            theirs.pop("validation_loss")
            theirs["seed"] = seed
            print(json.dumps(theirs), flush=True)
            runs.append((ours, theirs))
    mean = lambda k, i: sum(r[i][k] for r in runs) / len(runs)
    print(json.dumps({
        "summary": True,
        "seeds": [r[0]["seed"] for r in runs],
        "elastoss_test_mean_mm": mean("test_mean_mm", 0),
        "sklearn_test_mean_mm": mean("test_mean_mm", 1),
        "elastoss_test_max_mm": mean("test_max_mm", 0),
        "sklearn_test_max_mm": mean("test_max_mm", 1),
        "elastoss_epochs": mean("epochs", 0),
        "sklearn_epochs": mean("epochs", 1),
        "elastoss_seconds_per_epoch": mean("seconds_per_epoch", 0),
        "sklearn_seconds_per_epoch": mean("seconds_per_epoch", 1),
        "speed_ratio_per_epoch": mean("seconds_per_epoch", 1) / mean("seconds_per_epoch", 0),
        "cpu_speed_ratio_per_epoch":
            mean("cpu_seconds_per_epoch", 1) / mean("cpu_seconds_per_epoch", 0),
    }))


def fit_sklearn(args, data=None):
    x, y = data if data is not None else load(args.data)
    train, test = split(len(x), args)

    x_mean, x_std = x[train].mean(0), x[train].std(0)
    x_std[x_std == 0] = 1.0
    y_mean, y_std = y[train].mean(0), y[train].std(0)
    fit_cols = np.nonzero(y_std > 0)[0]  # constant outputs are predicted as their constant
    y_std[y_std == 0] = 1.0
    xs = (x - x_mean) / x_std
    ys = (y - y_mean) / y_std

    net = MLPRegressor(
        hidden_layer_sizes=(args.units,),
        activation=args.activation,
        solver="adam",
        alpha=args.alpha,
        batch_size=64,
        learning_rate_init=1e-3,
        beta_1=0.9,
        beta_2=0.999,
        epsilon=1e-8,
        max_iter=args.max_epochs,
        shuffle=True,
        random_state=args.seed,
        early_stopping=True,
        validation_fraction=0.1,
        n_iter_no_change=args.patience,
        tol=0.0,
    )
    t0, cpu0 = time.perf_counter(), time.process_time()
    net.fit(xs[train], ys[train][:, fit_cols])
    seconds, cpu = time.perf_counter() - t0, time.process_time() - cpu0

    pred = np.zeros((len(test), 3))
    pred[:, fit_cols] = net.predict(xs[test]).reshape(len(test), -1)
    pred = pred * y_std + y_mean
    err_mm = np.linalg.norm(pred - y[test], axis=1) * 1000.0
    return {
        "tool": "sklearn",
        "sklearn_version": __import__("sklearn").__version__,
        "train_rows": int(len(train)),
        "test_rows": int(len(test)),
        "epochs": int(net.n_iter_),
        "seconds": seconds,
        "seconds_per_epoch": seconds / net.n_iter_,
        "cpu_seconds_per_epoch": cpu / net.n_iter_,
        "test_mean_mm": float(err_mm.mean()),
        "test_max_mm": float(err_mm.max()),
        "best_epoch": int(np.argmax(net.validation_scores_)) + 1,
        # 1 - R^2 on the z-scored validation outputs: their MSE up to the ratio of the
        # validation rows' variance to the training rows' (about 1), comparable to the
        # validation loss elastoss reports.
        "validation_loss": [1.0 - s for s in net.validation_scores_],
    }


if __name__ == "__main__":
    main()
