#!/usr/bin/env python3
"""SciPy's basinhopping + L-BFGS-B on an elastoss-mlp/1 network: the reference the Rust
inverse (src/solve) is compared against.

For each goal [x, y] it minimises the miss in the ground plane,
    f(tau) = || x_hat(-tau, tau)[x, y] - goal ||        (the paper's eq. 3, default)
or 0.5 * ||...||^2 (--objective half-squared), over tau in [-0.5, 0.5]^6 from tau = 0,
with basinhopping(minimizer_kwargs={"method": "L-BFGS-B", "jac": True, "bounds": ...}) and
SciPy's defaults otherwise (niter 100, T 1, stepsize 0.5). It prints one JSON object:
per goal tau, residual_m (the unsquared miss), solve_ms, and the medians.

    compare_scipy_solve.py MODEL.json GOALS.json [--niter 100] [--seed 0] [--limit N]
        [--objective distance|half-squared] [--miss-tol M]
    compare_scipy_solve.py --write-random DIR [--goals 20] [--seed 1]
        writes DIR/model.json (random 12->64->3 tanh) and DIR/goals.json (reachable goals)

--miss-tol M stops a solve early, through basinhopping's callback, once a local minimum
misses by at most M metres (default: off, all niter hops, as SciPy does by default).
The model file format (src/model/io.rs; the README's model sections): a normalised value is
(raw - shift) / scale, hidden layers use `activation`, the last layer is linear, the output
is de-normalised with output_normalization.
"""

import argparse
import json
import math
import os
import statistics
import sys
import time

# One BLAS thread: L-BFGS-B's tiny 6-D linear algebra only pays thread wake-ups otherwise
# (on a busy 2-core machine that made each L-BFGS-B step ~100x slower). Set before numpy.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from scipy.optimize import basinhopping  # noqa: E402

TAU = 6
BOUND = 0.5

ACTIVATIONS = {
    # name: (activation, derivative from the pre-activation z and the activation a)
    "relu": (lambda z: np.maximum(z, 0.0), lambda z, a: (z > 0.0).astype(float)),
    "tanh": (np.tanh, lambda z, a: 1.0 - a * a),
    "sigmoid": (lambda z: 1.0 / (1.0 + np.exp(-z)), lambda z, a: a * (1.0 - a)),
}


class Network:
    """x_hat(-tau, tau) and its 3x6 Jacobian with respect to tau."""

    def __init__(self, model):
        if model.get("format") != "elastoss-mlp/1":
            raise ValueError(f"model: format {model.get('format')!r}, want elastoss-mlp/1")
        if model["inputs"] != 2 * TAU or model["outputs"] != 3:
            raise ValueError("model: want 12 inputs and 3 outputs")
        if model["activation"] not in ACTIVATIONS:
            raise ValueError(f"model: unknown activation {model['activation']!r}")
        self.act, self.dact = ACTIVATIONS[model["activation"]]
        inn, out = model["input_normalization"], model["output_normalization"]
        self.in_shift = np.array(inn["shift"], dtype=float)
        self.in_scale = np.array(inn["scale"], dtype=float)
        self.out_shift = np.array(out["shift"], dtype=float)
        self.out_scale = np.array(out["scale"], dtype=float)
        self.layers = [
            (np.array(l["weights"], dtype=float), np.array(l["bias"], dtype=float))
            for l in model["layers"]
        ]
        # d u / d tau for u = ((-tau, tau) - shift) / scale.
        d = np.zeros((2 * TAU, TAU))
        for k in range(TAU):
            d[k, k] = -1.0 / self.in_scale[k]
            d[TAU + k, k] = 1.0 / self.in_scale[TAU + k]
        self.first_jacobian = self.layers[0][0] @ d

    def predict(self, tau):
        raw = np.concatenate([-tau, tau])
        a = (raw - self.in_shift) / self.in_scale
        da = None
        last = len(self.layers) - 1
        for k, (w, b) in enumerate(self.layers):
            z = w @ a + b
            dz = self.first_jacobian if k == 0 else w @ da
            if k == last:
                a, da = z, dz
            else:
                a = self.act(z)
                da = self.dact(z, a)[:, None] * dz
        return a * self.out_scale + self.out_shift, da * self.out_scale[:, None]


def objective(net, goal, kind):
    def f(tau):
        y, jac = net.predict(tau)
        r = y[:2] - goal
        j = jac[:2]
        if kind == "half-squared":
            return 0.5 * float(r @ r), j.T @ r
        norm = float(np.linalg.norm(r))
        # The distance is not differentiable at r = 0; report a zero gradient there.
        grad = j.T @ r / norm if norm > 0.0 else np.zeros(TAU)
        return norm, grad

    return f


def miss(net, goal, tau):
    y, _ = net.predict(tau)
    return float(np.linalg.norm(y[:2] - goal))


def solve_all(net, goals, niter, seed, kind, miss_tol):
    bounds = [(-BOUND, BOUND)] * TAU
    rows = []
    for goal in goals:
        goal = np.array(goal, dtype=float)
        f = objective(net, goal, kind)
        callback = None
        if miss_tol > 0.0:
            f_tol = miss_tol if kind == "distance" else 0.5 * miss_tol * miss_tol
            callback = lambda x, fx, accept: bool(fx <= f_tol)  # noqa: E731
        start = time.perf_counter()
        res = basinhopping(
            f,
            np.zeros(TAU),
            niter=niter,
            minimizer_kwargs={"method": "L-BFGS-B", "jac": True, "bounds": bounds},
            callback=callback,
            rng=np.random.default_rng(seed),
        )
        ms = (time.perf_counter() - start) * 1e3
        rows.append(
            {
                "goal": goal.tolist(),
                "tau": res.x.tolist(),
                "residual_m": miss(net, goal, res.x),
                "solve_ms": ms,
                "hops": int(res.nit),
                "evaluations": int(res.nfev),
            }
        )
        print(f"goal {len(rows)}/{len(goals)}: {ms:.1f} ms, miss {rows[-1]['residual_m']:.3g} m",
              file=sys.stderr)
    return rows


def random_model(rng, hidden=64):
    """A random 12 -> hidden -> 3 tanh network in the file format (like the Rust bench's)."""
    def uniform(shape, a):
        return rng.uniform(-a, a, size=shape).tolist()

    return {
        "format": "elastoss-mlp/1",
        "inputs": 12,
        "outputs": 3,
        "activation": "tanh",
        "input_normalization": {"kind": "zscore", "shift": [0.0] * 12,
                                "scale": [1.0 / math.sqrt(12.0)] * 12},
        "output_normalization": {"kind": "zscore", "shift": [0.1, -0.2, -1.5],
                                 "scale": [1.0, 1.0, 1e-3]},
        "layers": [
            {"weights": uniform((hidden, 12), math.sqrt(3.0 / 12.0)), "bias": uniform(hidden, 0.5)},
            {"weights": uniform((3, hidden), math.sqrt(3.0 / hidden)), "bias": uniform(3, 0.1)},
        ],
    }


def write_random(directory, count, seed):
    rng = np.random.default_rng(seed)
    model = random_model(rng)
    net = Network(model)
    goals = [net.predict(rng.uniform(-BOUND, BOUND, TAU))[0][:2].tolist() for _ in range(count)]
    os.makedirs(directory, exist_ok=True)
    paths = {"model": os.path.join(directory, "model.json"),
             "goals": os.path.join(directory, "goals.json")}
    with open(paths["model"], "w") as fh:
        json.dump(model, fh)
    with open(paths["goals"], "w") as fh:
        json.dump(goals, fh)
    print(json.dumps({**paths, "count": count}))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", nargs="?")
    p.add_argument("goals", nargs="?")
    p.add_argument("--niter", type=int, default=100)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--limit", type=int, default=None, help="solve only the first N goals")
    p.add_argument("--objective", choices=["distance", "half-squared"], default="distance")
    p.add_argument("--miss-tol", type=float, default=0.0)
    p.add_argument("--write-random", metavar="DIR")
    p.add_argument("--goals-count", "--count", type=int, default=20, dest="count")
    a = p.parse_args()
    if a.write_random:
        write_random(a.write_random, a.count, a.seed if a.seed else 1)
        return
    if not (a.model and a.goals):
        p.error("MODEL and GOALS are required (or --write-random DIR)")
    with open(a.model) as fh:
        net = Network(json.load(fh))
    with open(a.goals) as fh:
        goals = json.load(fh)
    if a.limit is not None:
        goals = goals[: a.limit]
    if not goals or any(len(g) != 2 for g in goals):
        raise SystemExit("goals: want a non-empty list of [x, y]")
    rows = solve_all(net, goals, a.niter, a.seed, a.objective, a.miss_tol)
    residuals = [r["residual_m"] for r in rows]
    print(json.dumps({
        "solver": f"scipy {__import__('scipy').__version__} basinhopping + L-BFGS-B on {a.objective}",
        "niter": a.niter,
        "miss_tol_m": a.miss_tol,
        "goals": rows,
        "median_solve_ms": statistics.median(r["solve_ms"] for r in rows),
        "median_residual_m": statistics.median(residuals),
        "max_residual_m": max(residuals),
    }))


if __name__ == "__main__":
    try:
        main()
    except (OSError, ValueError, KeyError) as e:
        print(f"compare_scipy_solve: {e}", file=sys.stderr)
        sys.exit(1)
