//! The actuation: six numbers per phase shaped into a distributed couple along the arm.
//!
//! An actuation set tau = (a1, a2, a3, b1, b2, b3). The spatial profile m1(s) is the
//! not-a-knot cubic spline through (0, 0), (L/4, a1), (L/2, a2), (3L/4, a3), (L, 0);
//! m2(s) likewise with b1..b3. The couple density is c(s, t) = k (w_ru(t) m_ru(s) + w_fw(t) m_fw(s))
//! in the element frame (about d1 and d2), where the run-up set is weighted by
//! w_ru = S(t / T_ramp) (1 - S((t - T_ru) / T_ramp)) and the forward set by
//! w_fw = S((t - T_ru) / T_ramp), S(x) = 3x^2 - 2x^3 clamped to [0, 1]. With the paper's
//! tau_ru = -tau this is exactly u(t) m(s) with u going 0 -> -1 -> +1.

use crate::scenario::Scenario;
use crate::{Error, Result};

/// Six actuation values: (a1, a2, a3) shape the couple about d1, (b1, b2, b3) about d2.
pub type Tau = [f64; 6];

/// The run-up and forward actuation sets of one throw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// Applied during the run-up phase.
    pub run_up: Tau,
    /// Applied during the forward phase.
    pub forward: Tau,
}

impl Actuation {
    /// The paper's throw: the run-up applies -tau, the forward phase +tau.
    pub fn mirrored(tau: Tau) -> Actuation {
        Actuation {
            run_up: tau.map(|v| -v),
            forward: tau,
        }
    }

    /// The twelve network inputs (tau_ru, tau), ordered as the dataset's first columns.
    pub fn inputs(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        out[..6].copy_from_slice(&self.run_up);
        out[6..].copy_from_slice(&self.forward);
        out
    }

    /// Refuses values outside [-bound, bound], naming the set (`forward` or `run_up`).
    pub fn check_bounds(&self, bound: f64) -> Result<()> {
        check_tau("forward", &self.forward, bound)?;
        check_tau("run_up", &self.run_up, bound)
    }
}

/// Refuses a tau with a value outside [-bound, bound] or non-finite; `field` names it in the
/// message ("forward: b3 = 0.6 is outside the bound [-0.5, 0.5]").
pub fn check_tau(field: &str, tau: &Tau, bound: f64) -> Result<()> {
    const NAMES: [&str; 6] = ["a1", "a2", "a3", "b1", "b2", "b3"];
    for (value, name) in tau.iter().zip(NAMES) {
        if !value.is_finite() || value.abs() > bound {
            return Err(Error::invalid(
                field,
                format!("{name} = {value} is outside the bound [-{bound}, {bound}]"),
            ));
        }
    }
    Ok(())
}

/// S(x) = 3x^2 - 2x^3 on [0, 1], 0 below and 1 above.
pub fn smooth_step(x: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else if x >= 1.0 {
        1.0
    } else {
        x * x * (3.0 - 2.0 * x)
    }
}

/// The time profile: the weights (w_ru, w_fw) of the run-up and forward sets at time `t_s`.
#[derive(Debug, Clone, Copy)]
pub struct TimeProfile {
    run_up_s: f64,
    ramp_s: f64,
}

impl TimeProfile {
    /// The profile of a scenario.
    pub fn new(scenario: &Scenario) -> TimeProfile {
        TimeProfile {
            run_up_s: scenario.actuation.run_up_s,
            ramp_s: scenario.actuation.ramp_s,
        }
    }

    /// (w_ru, w_fw) at `t_s`.
    pub fn weights(&self, t_s: f64) -> (f64, f64) {
        let rise = smooth_step(t_s / self.ramp_s);
        let forward = smooth_step((t_s - self.run_up_s) / self.ramp_s);
        (rise * (1.0 - forward), forward)
    }
}

/// A not-a-knot cubic interpolating spline (the default of SciPy's `CubicSpline`).
///
/// Stored as knots, values and second derivatives M_i; the not-a-knot conditions make the
/// third derivative continuous at the second and the second-to-last knots.
#[derive(Debug, Clone)]
pub struct NotAKnotSpline {
    knots: Vec<f64>,
    values: Vec<f64>,
    second: Vec<f64>,
}

impl NotAKnotSpline {
    /// The spline through (knots[i], values[i]); needs at least 4 increasing knots.
    pub fn new(knots: &[f64], values: &[f64]) -> NotAKnotSpline {
        let n = knots.len();
        assert!(
            n >= 4 && values.len() == n,
            "not-a-knot needs 4 or more points"
        );
        let h: Vec<f64> = knots.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(h.iter().all(|&hi| hi > 0.0), "knots must increase");
        let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
        let mut rhs = nalgebra::DVector::<f64>::zeros(n);
        // Not-a-knot at knot 1: (M1 - M0) / h0 = (M2 - M1) / h1.
        a[(0, 0)] = h[1];
        a[(0, 1)] = -(h[0] + h[1]);
        a[(0, 2)] = h[0];
        for i in 1..n - 1 {
            a[(i, i - 1)] = h[i - 1];
            a[(i, i)] = 2.0 * (h[i - 1] + h[i]);
            a[(i, i + 1)] = h[i];
            rhs[i] =
                6.0 * ((values[i + 1] - values[i]) / h[i] - (values[i] - values[i - 1]) / h[i - 1]);
        }
        // Not-a-knot at knot n-2.
        a[(n - 1, n - 3)] = h[n - 2];
        a[(n - 1, n - 2)] = -(h[n - 3] + h[n - 2]);
        a[(n - 1, n - 1)] = h[n - 3];
        let second = a
            .lu()
            .solve(&rhs)
            .expect("the not-a-knot system is non-singular for increasing knots");
        NotAKnotSpline {
            knots: knots.to_vec(),
            values: values.to_vec(),
            second: second.iter().copied().collect(),
        }
    }

    /// The spline's value at `s` (extrapolates with the end pieces outside the knots).
    pub fn eval(&self, s: f64) -> f64 {
        let last = self.knots.len() - 2;
        let i = self.knots[1..=last]
            .iter()
            .position(|&k| s < k)
            .unwrap_or(last);
        let (x0, x1) = (self.knots[i], self.knots[i + 1]);
        let (y0, y1) = (self.values[i], self.values[i + 1]);
        let (m0, m1) = (self.second[i], self.second[i + 1]);
        let h = x1 - x0;
        let (a, b) = (x1 - s, s - x0);
        m0 * a * a * a / (6.0 * h)
            + m1 * b * b * b / (6.0 * h)
            + (y0 / h - m0 * h / 6.0) * a
            + (y1 / h - m1 * h / 6.0) * b
    }
}

/// The spatial profile m(s) of one direction through (0,0), (L/4,c1), (L/2,c2), (3L/4,c3), (L,0).
pub fn spatial_profile(length_m: f64, controls: [f64; 3]) -> NotAKnotSpline {
    let knots: Vec<f64> = (0..5).map(|i| length_m * i as f64 / 4.0).collect();
    NotAKnotSpline::new(&knots, &[0.0, controls[0], controls[1], controls[2], 0.0])
}

/// Per-element couples (N*m, about d1 and d2) of one actuation set at unit time weight:
/// k * m(s_e) * l_hat at each element centre s_e.
#[derive(Debug, Clone)]
pub struct ElementCouples {
    pub d1: Vec<f64>,
    pub d2: Vec<f64>,
}

impl ElementCouples {
    /// The couples of `tau` on the scenario's elements.
    pub fn new(scenario: &Scenario, tau: &Tau) -> ElementCouples {
        let n = scenario.rod.elements;
        let l_hat = scenario.element_length_m();
        let scale = scenario.actuation.torque_density_scale_nm_per_m * l_hat;
        let m1 = spatial_profile(scenario.rod.length_m, [tau[0], tau[1], tau[2]]);
        let m2 = spatial_profile(scenario.rod.length_m, [tau[3], tau[4], tau[5]]);
        let centre = |e: usize| (e as f64 + 0.5) * l_hat;
        ElementCouples {
            d1: (0..n).map(|e| scale * m1.eval(centre(e))).collect(),
            d2: (0..n).map(|e| scale * m2.eval(centre(e))).collect(),
        }
    }
}
