"""Times one paper throw in PyElastica 1.0.0, the anchor of the simulator benchmark.

The same rod, clamp, gravity, uniform analytical damper, position Verlet and spline torque
field as src/rod and src/actuation (and as the reference throws in tests/data). Prints one
JSON object: the median wall time of a throw to the release (4200 steps) after numba has
compiled, and the landing point, so the run also cross-checks elastoss.

    pip install pyelastica==1.0.0 scipy
    python3 benches/pyelastica_throw.py [--repeats 5] [--scenario assets/scenarios/paper.json]
"""

import argparse
import json
import statistics
import time

import elastica as ea
import numpy as np
from scipy.interpolate import CubicSpline


class SplineCouple(ea.NoForces):
    """c(s, t) = k (w_ru(t) m_ru(s) + w_fw(t) m_fw(s)) about d1, d2, on each element."""

    def __init__(self, scenario, tau_ru, tau):
        super().__init__()
        rod, act = scenario["rod"], scenario["actuation"]
        n, length = rod["elements"], rod["length_m"]
        l_hat = length / n
        centres = (np.arange(n) + 0.5) * l_hat
        knots = np.linspace(0.0, length, 5)

        def couples(t6):
            m1 = CubicSpline(knots, [0, *t6[0:3], 0], bc_type="not-a-knot")(centres)
            m2 = CubicSpline(knots, [0, *t6[3:6], 0], bc_type="not-a-knot")(centres)
            out = np.zeros((3, n))
            out[0], out[1] = m1, m2
            return act["torque_density_scale_nm_per_m"] * l_hat * out

        self.run_up, self.forward = couples(tau_ru), couples(tau)
        self.t_ru, self.ramp = act["run_up_s"], act["ramp_s"]

    @staticmethod
    def smooth(x):
        x = min(max(x, 0.0), 1.0)
        return x * x * (3.0 - 2.0 * x)

    def apply_torques(self, system, time=0.0):
        forward = self.smooth((time - self.t_ru) / self.ramp)
        run_up = self.smooth(time / self.ramp) * (1.0 - forward)
        system.external_torques += run_up * self.run_up + forward * self.forward


class Arm(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):
    pass


def paper_throw(scenario, tau):
    rod_p = scenario["rod"]
    dt = scenario["time_step_s"]
    sim = Arm()
    rod = ea.CosseratRod.straight_rod(
        rod_p["elements"], np.zeros(3), np.array([0.0, 0.0, -1.0]), np.array([1.0, 0.0, 0.0]),
        rod_p["length_m"], rod_p["radius_m"], rod_p["density_kg_m3"],
        youngs_modulus=rod_p["youngs_modulus_pa"], shear_modulus=rod_p["shear_modulus_pa"],
    )
    sim.append(rod)
    sim.constrain(rod).using(ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,))
    sim.add_forcing_to(rod).using(ea.GravityForces, acc_gravity=np.array([0.0, 0.0, -scenario["gravity_m_s2"]]))
    sim.add_forcing_to(rod).using(SplineCouple, scenario, [-v for v in tau], tau)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, uniform_damping_constant=rod_p["damping_per_s"], time_step=dt)
    sim.finalize()
    stepper = ea.PositionVerlet()
    steps = round(scenario["release_s"] / dt)
    start = time.perf_counter()
    ea.integrate(stepper, sim, steps * dt, steps, progress_bar=False)
    seconds = time.perf_counter() - start
    x0, v = rod.position_collection[:, -1].copy(), rod.velocity_collection[:, -1].copy()
    g, zg = scenario["gravity_m_s2"], scenario["ground_z_m"]
    tf = (v[2] + np.sqrt(v[2] ** 2 + 2 * g * (x0[2] - zg))) / g
    return seconds, [x0[0] + v[0] * tf, x0[1] + v[1] * tf, zg]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenario", default="assets/scenarios/paper.json")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    scenario = json.load(open(args.scenario))
    tau = [0.5, -0.3, 0.1, -0.1, 0.3, -0.5]
    paper_throw(scenario, tau)  # numba compiles on the first throw
    times, landing = [], None
    for _ in range(args.repeats):
        seconds, landing = paper_throw(scenario, tau)
        times.append(seconds)
    print(json.dumps({
        "pyelastica_version": getattr(ea, "__version__", "1.0.0"),
        "steps": round(scenario["release_s"] / scenario["time_step_s"]),
        "median_s": statistics.median(times),
        "times_s": times,
        "landing": landing,
    }))


if __name__ == "__main__":
    main()
