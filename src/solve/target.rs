//! Aiming at any target ([`crate::target`]) through the release model: Basin-Hopping on
//!
//!   f(tau) = 1/2 ||h(s(tau)) - aim||^2 + 1/2 w sum_k max(0, margin - c_k(s(tau)))^2
//!
//! where s is the predicted release state, h the target's hit point and c_k the clearances of
//! its constraints (a box's rim and floor crossings inside its walls, the flight over each
//! wall). The penalty weight w is large (1e4: a centimetre short of the margin costs as much
//! as a metre of miss), so a throw that meets the goal and its constraints wins over any
//! that does not, and where none can, the one that comes closest to clearing them. The
//! gradient is exact: the flight geometry is written over dual numbers seeded with the
//! release model's Jacobian.

use super::goal::{Aiming, Solution, SolveOptions};
use super::{BasinHopping, Bounds};
use crate::actuation::Tau;
use crate::model::{Predictor, RELEASE};
use crate::target::{constant_state, Dual, DualState, Flight, Meeting, Target, Wall};
use crate::throw::ThrowOutcome;
use crate::Result;
use std::time::Instant;

/// The penalty weight w of a constraint's shortfall (see the module documentation).
const PENALTY_WEIGHT: f64 = 1e4;

/// The clearance margin a solver keeps from box walls and over walls by default, in metres.
pub const DEFAULT_MARGIN_M: f64 = 0.01;

/// What a search is judged on: the release model, the target and its walls.
pub struct Aimed<'a> {
    predictor: &'a Predictor<RELEASE>,
    pub target: Target,
    pub walls: Vec<Wall>,
    pub flight: Flight,
    /// Clearance kept from every constraint by the search, in metres.
    pub margin_m: f64,
}

/// Solves one target (with its walls) on the release model; reusable across aims.
pub struct TargetSolver<'a> {
    pub aimed: Aimed<'a>,
    hopper: BasinHopping<6>,
    bounds: Bounds<6>,
    tau_bound: f64,
    /// Start points of a search given none.
    pub starts: Vec<Tau>,
    /// Whether `starts` are the inverse's answer (not the centre of the box).
    pub warm_started: bool,
}

impl<'a> TargetSolver<'a> {
    /// A solver for `target` and `walls` on the release model's `predictor`.
    pub fn new(
        predictor: &'a Predictor<RELEASE>,
        target: Target,
        walls: Vec<Wall>,
        flight: Flight,
        tau_bound: f64,
        options: &SolveOptions,
    ) -> Result<TargetSolver<'a>> {
        Ok(TargetSolver {
            aimed: Aimed {
                predictor,
                target,
                walls,
                flight,
                margin_m: DEFAULT_MARGIN_M,
            },
            hopper: options.hopper()?,
            bounds: Bounds::uniform(-tau_bound, tau_bound)?,
            tau_bound,
            starts: vec![[0.0; 6]],
            warm_started: false,
        })
    }

    /// The actuation whose predicted hit point is nearest `aim` under the constraints, from
    /// `starts` (when empty: [`TargetSolver::starts`]).
    pub fn solve(&mut self, aim: [f64; 2], starts: &[Tau]) -> Result<Solution> {
        let started = Instant::now();
        let starts = if starts.is_empty() {
            &self.starts[..]
        } else {
            starts
        };
        let aimed = &self.aimed;
        let mut f = |tau: &[f64; 6], g: &mut [f64; 6]| aimed.objective(tau, aim, g);
        let best = self.hopper.minimize(&mut f, starts, &self.bounds)?;
        let solve_ms = started.elapsed().as_secs_f64() * 1e3;
        let (predicted, predicted_miss_m) = match aimed.predicted_meeting(&best.x) {
            Some(m) => {
                let [x, y, _] = m.arrival.map(|d| d.value);
                let goal = aimed.target.goal();
                let miss = [
                    m.miss[0].value + goal[0] - aim[0],
                    m.miss[1].value + goal[1] - aim[1],
                ];
                let z = aimed.target.height_m(aimed.flight.ground_z_m);
                ([x, y, z], miss[0].hypot(miss[1]))
            }
            None => ([f64::NAN; 3], f64::INFINITY),
        };
        Ok(Solution {
            tau: best.x,
            predicted,
            predicted_miss_m,
            solve_ms,
            local_minimizations: best.local_minimizations,
            evaluations: best.evaluations,
        })
    }
}

impl Aimed<'_> {
    /// The predicted release state at `tau` (position, velocity).
    pub fn predicted_release(&self, tau: &Tau) -> [f64; RELEASE] {
        self.predictor.predict_tau(tau)
    }

    /// The predicted release state at `tau` as duals carrying d/dtau.
    fn predicted_state(&self, tau: &Tau) -> DualState {
        let (state, jacobian) = self.predictor.predict_with_jacobian(tau);
        std::array::from_fn(|i| Dual {
            value: state[i],
            derivative: jacobian[i],
        })
    }

    /// How the predicted flight at `tau` meets the target.
    pub fn predicted_meeting(&self, tau: &Tau) -> Option<Meeting> {
        self.target
            .meet(&self.predicted_state(tau), &self.flight, &self.walls)
    }

    /// f and its gradient at `tau` for `aim` (see the module documentation).
    fn objective(&self, tau: &Tau, aim: [f64; 2], gradient: &mut [f64; 6]) -> f64 {
        let state = self.predicted_state(tau);
        let Some(meeting) = self.target.meet(&state, &self.flight, &self.walls) else {
            // Never as high as the target: climb towards it, worse than any throw that gets
            // there (f is then at most of the order of the workspace's size squared).
            let apex = apex_dual(&state, self.flight.gravity_m_s2);
            let short = Dual::constant(self.target.height_m(self.flight.ground_z_m)) - apex;
            *gradient = (short * PENALTY_WEIGHT).derivative.map(|d| d * short.value);
            return 1e3 + 0.5 * PENALTY_WEIGHT * short.value * short.value;
        };
        let goal = self.target.goal();
        let shift = [goal[0] - aim[0], goal[1] - aim[1]];
        let mut f = 0.0;
        *gradient = [0.0; 6];
        let mut add = |r: Dual, weight: f64| {
            f += 0.5 * weight * r.value * r.value;
            for (g, d) in gradient.iter_mut().zip(r.derivative) {
                *g += weight * r.value * d;
            }
        };
        add(meeting.miss[0] + shift[0], 1.0);
        add(meeting.miss[1] + shift[1], 1.0);
        for c in meeting.clearances() {
            let short = Dual::constant(self.margin_m) - c;
            if short.value > 0.0 {
                add(short, PENALTY_WEIGHT);
            }
        }
        f
    }
}

/// The apex height of the flight from `s`, as a dual.
fn apex_dual(s: &DualState, gravity_m_s2: f64) -> Dual {
    let vz = s[5];
    let rising = if vz.value > 0.0 {
        vz
    } else {
        Dual::constant(0.0)
    };
    s[2] + rising * rising * (0.5 / gravity_m_s2)
}

impl Aiming for TargetSolver<'_> {
    fn tau_bound(&self) -> f64 {
        self.tau_bound
    }

    fn jacobian(&self, tau: &Tau) -> [[f64; 6]; 2] {
        match self.aimed.predicted_meeting(tau) {
            Some(m) => [m.miss[0].derivative, m.miss[1].derivative],
            None => [[0.0; 6]; 2],
        }
    }

    fn solve_for(&mut self, aim: [f64; 2], start: &Tau) -> Result<Tau> {
        Ok(self.solve(aim, &[*start])?.tau)
    }

    fn hit_point(&self, outcome: &ThrowOutcome) -> ([f64; 2], bool) {
        let aimed = &self.aimed;
        let goal = aimed.target.goal();
        match aimed.target.meet(
            &constant_state(&outcome.release),
            &aimed.flight,
            &aimed.walls,
        ) {
            Some(m) => (
                [goal[0] + m.miss[0].value, goal[1] + m.miss[1].value],
                m.clearance_m().is_none_or(|c| c > 0.0),
            ),
            None => {
                let [x, y, _] = outcome.landing_point_m;
                ([x, y], false)
            }
        }
    }
}
