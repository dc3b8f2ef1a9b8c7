#!/usr/bin/env python3
"""Write a synthetic dataset CSV with the real dataset's header and grid layout.

The 6^6 grid over (a1, a2, a3, b1, b2, b3) in the given level order, tau_ru = -tau, and a
smooth nonlinear "landing" of a few metres (landing_z constant, like the ground plane), so the
model and the scikit-learn comparison can be exercised before the simulated dataset exists.

usage: make_synthetic_csv.py OUT.csv [--levels 0.5,0.3,0.1,-0.1,-0.3,-0.5]
"""
import argparse
import itertools
import math

HEADER = (
    "tau_ru_a1,tau_ru_a2,tau_ru_a3,tau_ru_b1,tau_ru_b2,tau_ru_b3,"
    "tau_a1,tau_a2,tau_a3,tau_b1,tau_b2,tau_b3,"
    "landing_x,landing_y,landing_z,release_x,release_y,release_z,"
    "release_vx,release_vy,release_vz,tip_end_x,tip_end_y,tip_end_z"
)


def landing(t):
    """A smooth, coupled, nonlinear map from the six forward values to a ground point."""
    a1, a2, a3, b1, b2, b3 = t
    # Bending of the two planes, weighted along the arm.
    p = 1.6 * a1 + 1.1 * a2 + 0.6 * a3
    q = 1.6 * b1 + 1.1 * b2 + 0.6 * b3
    r = math.hypot(p, q)
    # Throw distance saturates with the bend (tanh(k r) / r is smooth at r = 0) ...
    g = 2.4 * math.tanh(0.9 * r) / r if r > 1e-12 else 2.4 * 0.9
    g *= 1.0 + 0.1 * math.sin(3.0 * (a2 - b2))
    # ... and a coupling twist turns the direction.
    ang = 0.3 * (a3 * b1 - b3 * a1) + 0.2 * a2 * b2
    c, s = math.cos(ang), math.sin(ang)
    x = g * (c * p - s * q) + 0.05 * a1 * b2
    y = g * (s * p + c * q) + 0.05 * a2 * b3
    return x, y, -1.5


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--levels", default="0.5,0.3,0.1,-0.1,-0.3,-0.5")
    args = ap.parse_args()
    levels = [float(v) for v in args.levels.split(",")]
    with open(args.out, "w") as f:
        f.write(HEADER + "\n")
        for t in itertools.product(levels, repeat=6):
            x, y, z = landing(t)
            ru = [-v for v in t]
            extra = [0.3 * x, 0.3 * y, -0.9, 2.0 * x, 2.0 * y, 1.0, 0.2 * x, 0.2 * y, -0.95]
            vals = ru + list(t) + [x, y, z] + extra
            f.write(",".join(repr(float(v)) for v in vals) + "\n")


if __name__ == "__main__":
    main()
