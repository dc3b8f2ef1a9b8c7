//! The optimiser core: L-BFGS-B on problems with known answers, Basin-Hopping on a planted
//! local minimum, determinism and the early stops.

use elastoss::solve::{
    distance_from_half_squared, half_squared_from_distance, BasinHopping, BasinHoppingOptions,
    Bounds, HalfSquaredNorm, HoppingStop, Lbfgsb, LbfgsbOptions, LocalMinimizer, LocalMinimum,
    Objective, Residuals, Termination,
};
use nalgebra::{DMatrix, DVector};

/// Tight tolerances for answers checked to 1e-8.
fn tight() -> LbfgsbOptions {
    LbfgsbOptions {
        pgtol: 1e-12,
        ftol: 0.0,
        ..LbfgsbOptions::default()
    }
}

/// f(x) = ½ (x - c)ᵀ A (x - c) with A symmetric positive definite and coupled.
struct Quadratic {
    a: [[f64; 4]; 4],
    c: [f64; 4],
    calls: usize,
}

impl Quadratic {
    fn new(c: [f64; 4]) -> Self {
        let a = [
            [4.0, 1.0, 0.5, 0.0],
            [1.0, 3.0, 0.2, 0.3],
            [0.5, 0.2, 2.0, 0.4],
            [0.0, 0.3, 0.4, 1.5],
        ];
        Quadratic { a, c, calls: 0 }
    }
}

impl Objective<4> for Quadratic {
    fn value_and_gradient(&mut self, x: &[f64; 4], grad: &mut [f64; 4]) -> f64 {
        self.calls += 1;
        let e: Vec<f64> = (0..4).map(|i| x[i] - self.c[i]).collect();
        let mut f = 0.0;
        for i in 0..4 {
            grad[i] = (0..4).map(|j| self.a[i][j] * e[j]).sum();
            f += 0.5 * e[i] * grad[i];
        }
        f
    }
}

#[test]
fn quadratic_with_interior_minimum_is_solved_exactly() {
    let c = [0.1, -0.2, 0.3, -0.05];
    let mut q = Quadratic::new(c);
    let bounds = Bounds::uniform(-0.5, 0.5).unwrap();
    let mut solver = Lbfgsb::new(tight()).unwrap();
    let m = solver.minimize(&mut q, &[0.4, 0.4, -0.4, 0.4], &bounds);
    for i in 0..4 {
        assert!((m.x[i] - c[i]).abs() < 1e-8, "x = {:?}, want {c:?}", m.x);
    }
    assert!(m.f < 1e-15);
    assert!(m.termination.is_converged(), "{:?}", m.termination);
    // Its counters are honest.
    assert_eq!(m.evaluations, q.calls);
    assert!(
        m.iterations >= 1 && m.iterations < 50,
        "{} iterations",
        m.iterations
    );
}

#[test]
fn quadratic_with_minimum_outside_the_box_ends_at_the_kkt_point() {
    // The unconstrained minimum is outside in coordinates 0 and 2.
    let c = [1.5, -0.1, -2.0, 0.2];
    let lower = [-0.5, -1.0, -0.5, -1.0];
    let upper = [0.5, 1.0, 0.5, 1.0];
    let bounds = Bounds::new(lower, upper).unwrap();
    let mut q = Quadratic::new(c);
    let mut solver = Lbfgsb::new(tight()).unwrap();
    let m = solver.minimize(&mut q, &[0.0; 4], &bounds);
    assert!(m.termination.is_converged(), "{:?}", m.termination);

    // KKT: a free coordinate has zero gradient; one at a bound a gradient pointing outwards.
    let mut g = [0.0; 4];
    q.value_and_gradient(&m.x, &mut g);
    let mut active = [false; 4];
    for i in 0..4 {
        if m.x[i] == lower[i] {
            active[i] = true;
            assert!(
                g[i] >= 0.0,
                "coordinate {i} at lower bound with gradient {}",
                g[i]
            );
        } else if m.x[i] == upper[i] {
            active[i] = true;
            assert!(
                g[i] <= 0.0,
                "coordinate {i} at upper bound with gradient {}",
                g[i]
            );
        } else {
            // Armijo compares values of f ~ 1, which resolves |g| to about sqrt(eps) only.
            assert!(
                g[i].abs() < 1e-7,
                "free coordinate {i} has gradient {}",
                g[i]
            );
        }
    }
    assert_eq!(active, [true, false, true, false], "x = {:?}", m.x);

    // The exact answer: with the active set fixed, the free coordinates solve
    // A_FF (x_F - c_F) = -A_FB (x_B - c_B).
    let free = [1, 3];
    let bound = [0, 2];
    let a_ff = DMatrix::from_fn(2, 2, |i, j| q.a[free[i]][free[j]]);
    let rhs = DVector::from_fn(2, |i, _| {
        -bound
            .iter()
            .map(|&b| q.a[free[i]][b] * (m.x[b] - c[b]))
            .sum::<f64>()
    });
    let e_f = a_ff.lu().solve(&rhs).unwrap();
    assert_eq!([m.x[0], m.x[2]], [0.5, -0.5]);
    for (k, &i) in free.iter().enumerate() {
        let exact = c[i] + e_f[k];
        assert!(
            (m.x[i] - exact).abs() < 1e-8,
            "x[{i}] = {}, exact {exact}",
            m.x[i]
        );
    }
}

/// The N-dimensional Rosenbrock function Σ 100 (x_{i+1} - x_i²)² + (1 - x_i)².
fn rosenbrock<const N: usize>(x: &[f64; N], g: &mut [f64; N]) -> f64 {
    *g = [0.0; N];
    let mut f = 0.0;
    for i in 0..N - 1 {
        let a = x[i + 1] - x[i] * x[i];
        let b = 1.0 - x[i];
        f += 100.0 * a * a + b * b;
        g[i] += -400.0 * x[i] * a - 2.0 * b;
        g[i + 1] += 200.0 * a;
    }
    f
}

#[test]
fn rosenbrock_in_a_box_converges_to_its_minimum() {
    let bounds = Bounds::uniform(-2.0, 2.0).unwrap();
    let mut solver = Lbfgsb::new(tight()).unwrap();
    let m = solver.minimize(&mut rosenbrock::<2>, &[-1.2, 1.0], &bounds);
    assert!(m.termination.is_converged(), "{:?}", m.termination);
    assert!(
        (m.x[0] - 1.0).abs() < 1e-8 && (m.x[1] - 1.0).abs() < 1e-8,
        "{:?}",
        m.x
    );
    assert!(m.iterations < 200, "{} iterations", m.iterations);

    let bounds6 = Bounds::uniform(-2.0, 2.0).unwrap();
    let mut solver6 = Lbfgsb::new(tight()).unwrap();
    // (From x0 = -1 the 6-D function has a genuine local minimum near (-0.99, 0.98, ...).)
    let m6 = solver6.minimize(
        &mut rosenbrock::<6>,
        &[0.0, 1.5, -0.5, 0.0, 1.2, -1.5],
        &bounds6,
    );
    for v in m6.x {
        assert!((v - 1.0).abs() < 1e-7, "{:?}", m6.x);
    }
}

#[test]
fn rosenbrock_with_an_active_bound_ends_on_the_bound() {
    // With x0 <= 0.5 the minimum is at x0 = 0.5, x1 = x0² = 0.25, f = 0.25.
    let bounds = Bounds::new([-2.0, -2.0], [0.5, 2.0]).unwrap();
    let mut solver = Lbfgsb::new(tight()).unwrap();
    let m = solver.minimize(&mut rosenbrock::<2>, &[-1.2, 1.0], &bounds);
    assert_eq!(m.x[0], 0.5);
    assert!((m.x[1] - 0.25).abs() < 1e-8, "{:?}", m.x);
    assert!((m.f - 0.25).abs() < 1e-12);
}

#[test]
fn scipy_default_tolerances_stop_early_but_close() {
    let bounds = Bounds::uniform(-2.0, 2.0).unwrap();
    let mut solver = Lbfgsb::new(LbfgsbOptions::default()).unwrap();
    let m = solver.minimize(&mut rosenbrock::<2>, &[-1.2, 1.0], &bounds);
    assert!(matches!(
        m.termination,
        Termination::ProjectedGradient | Termination::FunctionChange
    ));
    assert!(
        (m.x[0] - 1.0).abs() < 1e-3 && (m.x[1] - 1.0).abs() < 1e-3,
        "{:?}",
        m.x
    );
}

#[test]
fn limits_targets_and_bad_starts_are_reported() {
    let bounds = Bounds::uniform(-2.0, 2.0).unwrap();
    let limited = LbfgsbOptions {
        max_iterations: 3,
        ..tight()
    };
    let m = Lbfgsb::new(limited)
        .unwrap()
        .minimize(&mut rosenbrock::<2>, &[-1.2, 1.0], &bounds);
    assert_eq!(m.termination, Termination::MaxIterations);
    assert_eq!(m.iterations, 3);

    let few_calls = LbfgsbOptions {
        max_evaluations: 5,
        ..tight()
    };
    let m = Lbfgsb::new(few_calls)
        .unwrap()
        .minimize(&mut rosenbrock::<2>, &[-1.2, 1.0], &bounds);
    assert_eq!(m.termination, Termination::MaxEvaluations);
    assert!(m.evaluations <= 5);

    let target = LbfgsbOptions {
        f_target: 1e-3,
        ..tight()
    };
    let m = Lbfgsb::new(target)
        .unwrap()
        .minimize(&mut rosenbrock::<2>, &[-1.2, 1.0], &bounds);
    assert_eq!(m.termination, Termination::TargetReached);
    assert!(m.f <= 1e-3 && m.f > 1e-12);

    let mut nan = |_: &[f64; 2], g: &mut [f64; 2]| {
        *g = [0.0; 2];
        f64::NAN
    };
    let m = Lbfgsb::new(tight())
        .unwrap()
        .minimize(&mut nan, &[0.0; 2], &bounds);
    assert_eq!(m.termination, Termination::NonFiniteStart);
    assert!(!m.termination.is_converged());
}

#[test]
fn a_start_outside_the_box_is_projected_first() {
    let bounds = Bounds::uniform(-1.0, 1.0).unwrap();
    let mut seen_outside = false;
    let mut f = |x: &[f64; 2], g: &mut [f64; 2]| {
        seen_outside |= x.iter().any(|v| v.abs() > 1.0);
        g[0] = 2.0 * x[0];
        g[1] = 2.0 * (x[1] - 0.5);
        x[0] * x[0] + (x[1] - 0.5).powi(2)
    };
    let m = Lbfgsb::new(tight())
        .unwrap()
        .minimize(&mut f, &[5.0, -7.0], &bounds);
    assert!(!seen_outside, "the objective was called outside the box");
    assert!(
        m.x[0].abs() < 1e-10 && (m.x[1] - 0.5).abs() < 1e-10,
        "{:?}",
        m.x
    );
}

#[test]
fn bad_options_and_bounds_are_refused() {
    assert!(Bounds::new([0.0, 1.0], [1.0, 0.5]).is_err());
    assert!(Bounds::new([f64::NAN], [1.0]).is_err());
    assert!(Bounds::<1>::new([f64::INFINITY], [f64::INFINITY]).is_err());
    assert!(Bounds::<1>::new([f64::NEG_INFINITY], [f64::INFINITY]).is_ok());
    assert!(Lbfgsb::<2>::new(LbfgsbOptions {
        memory: 0,
        ..LbfgsbOptions::default()
    })
    .is_err());
    assert!(Lbfgsb::<2>::new(LbfgsbOptions {
        pgtol: f64::NAN,
        ..LbfgsbOptions::default()
    })
    .is_err());
    let zero_step = BasinHoppingOptions {
        stepsize: 0.0,
        ..BasinHoppingOptions::default()
    };
    assert!(BasinHopping::<2>::new(zero_step, LbfgsbOptions::default()).is_err());
    let mut hopper =
        BasinHopping::<2>::new(BasinHoppingOptions::default(), LbfgsbOptions::default()).unwrap();
    let bounds = Bounds::uniform(-1.0, 1.0).unwrap();
    let err = hopper
        .minimize(&mut rosenbrock::<2>, &[], &bounds)
        .unwrap_err();
    assert!(err.message().contains("no start"), "{err}");
    assert!(hopper
        .minimize(&mut rosenbrock::<2>, &[[f64::NAN, 0.0]], &bounds)
        .is_err());
}

/// Two residuals of three unknowns, to check ½‖r‖² against finite differences.
struct Curve;

impl Residuals<2, 3> for Curve {
    fn residuals_and_jacobian(&mut self, x: &[f64; 3], r: &mut [f64; 2], j: &mut [[f64; 3]; 2]) {
        r[0] = x[0].sin() * x[1] - 0.3 + x[2] * x[2];
        r[1] = x[0] * x[1] * x[2] + 0.1;
        j[0] = [x[0].cos() * x[1], x[0].sin(), 2.0 * x[2]];
        j[1] = [x[1] * x[2], x[0] * x[2], x[0] * x[1]];
    }
}

#[test]
fn half_squared_norm_has_the_gauss_newton_gradient() {
    let mut f = HalfSquaredNorm::new(Curve);
    let x = [0.4, -0.7, 0.2];
    let mut g = [0.0; 3];
    let f0 = f.value_and_gradient(&x, &mut g);
    let h = 1e-6;
    for i in 0..3 {
        let (mut xp, mut xm) = (x, x);
        xp[i] += h;
        xm[i] -= h;
        let mut scratch = [0.0; 3];
        let fd = (f.value_and_gradient(&xp, &mut scratch)
            - f.value_and_gradient(&xm, &mut scratch))
            / (2.0 * h);
        assert!((fd - g[i]).abs() < 1e-8, "d/dx{i}: {fd} vs {}", g[i]);
    }
    let mut r = [0.0; 2];
    let mut j = [[0.0; 3]; 2];
    Curve.residuals_and_jacobian(&x, &mut r, &mut j);
    let norm = (r[0] * r[0] + r[1] * r[1]).sqrt();
    assert!((distance_from_half_squared(f0) - norm).abs() < 1e-15);
    assert!((half_squared_from_distance(norm) - f0).abs() < 1e-15);

    // Zero residual is reachable here: the least-squares form drives it to rounding error.
    let tol = half_squared_from_distance(1e-12);
    // pgtol 0: the gradient Jᵀr shrinks with the residual, so any gradient test would
    // stop before the miss is small.
    let options = LbfgsbOptions {
        f_target: tol,
        pgtol: 0.0,
        ..tight()
    };
    let bounds = Bounds::uniform(-1.0, 1.0).unwrap();
    let m = Lbfgsb::new(options).unwrap().minimize(&mut f, &x, &bounds);
    assert_eq!(m.termination, Termination::TargetReached);
    assert!(distance_from_half_squared(m.f) <= 1e-12);
}

/// A wide shallow bowl around `LOCAL` and a deeper narrow Gaussian well at `GLOBAL`:
/// f(x) = ½‖x - LOCAL‖² - exp(-‖x - GLOBAL‖² / (2σ²)).
const LOCAL: [f64; 2] = [-0.4, -0.4];
// The hop from LOCAL must land within about 2σ of GLOBAL: with these numbers Basin-Hopping's
// defaults find it for 200 of 200 seeds tried (for 65 % with GLOBAL 0.3, σ 0.12).
const GLOBAL: [f64; 2] = [0.25, 0.25];
const SIGMA: f64 = 0.15;

fn planted(x: &[f64; 2], g: &mut [f64; 2]) -> f64 {
    let mut bowl = 0.0;
    let mut dist2 = 0.0;
    for i in 0..2 {
        bowl += 0.5 * (x[i] - LOCAL[i]).powi(2);
        dist2 += (x[i] - GLOBAL[i]).powi(2);
    }
    let well = (-dist2 / (2.0 * SIGMA * SIGMA)).exp();
    for i in 0..2 {
        g[i] = (x[i] - LOCAL[i]) + well * (x[i] - GLOBAL[i]) / (SIGMA * SIGMA);
    }
    bowl - well
}

fn planted_bounds() -> Bounds<2> {
    Bounds::uniform(-1.0, 1.0).unwrap()
}

fn in_global_basin(x: &[f64; 2]) -> bool {
    (x[0] - GLOBAL[0]).hypot(x[1] - GLOBAL[1]) < 0.1
}

#[test]
fn basin_hopping_escapes_a_planted_local_minimum() {
    let x0 = [-0.35, -0.45];
    let bounds = planted_bounds();
    let local = Lbfgsb::new(tight())
        .unwrap()
        .minimize(&mut planted, &x0, &bounds);
    assert!(
        (local.x[0] - LOCAL[0]).abs() < 1e-6 && (local.x[1] - LOCAL[1]).abs() < 1e-6,
        "the local minimiser alone should stay in the shallow basin: {:?}",
        local.x
    );
    assert!(local.f > -1e-6);

    for seed in 0..10 {
        let options = BasinHoppingOptions {
            seed,
            ..BasinHoppingOptions::default()
        };
        let mut hopper = BasinHopping::new(options, tight()).unwrap();
        let best = hopper.minimize(&mut planted, &[x0], &bounds).unwrap();
        assert!(in_global_basin(&best.x), "seed {seed}: {:?}", best);
        assert!(best.f < -0.5, "seed {seed}: f = {}", best.f);
        assert_eq!(best.iterations, 100);
        assert_eq!(best.stop, HoppingStop::Iterations);
        assert_eq!(best.local_minimizations, 101);
        assert!(best.evaluations > best.local_minimizations);
        assert!(best.accepted > 0 && best.accepted <= 100);
        // The step size adapted twice (hops 50 and 100) by a factor 0.9 either way.
        let ratio = best.stepsize / 0.5;
        assert!(
            [0.81, 0.9 / 0.9, 1.0 / 0.81]
                .iter()
                .any(|r| (ratio - r).abs() < 1e-12),
            "step size {}",
            best.stepsize
        );
    }
}

#[test]
fn basin_hopping_is_deterministic_for_a_seed() {
    let bounds = planted_bounds();
    let run = |seed| {
        let options = BasinHoppingOptions {
            seed,
            ..BasinHoppingOptions::default()
        };
        BasinHopping::new(options, tight())
            .unwrap()
            .minimize(&mut planted, &[[-0.35, -0.45]], &bounds)
            .unwrap()
    };
    let a = run(7);
    let b = run(7);
    assert_eq!(a, b);
    // Reusing one solver gives the same answer as a fresh one.
    let mut hopper = BasinHopping::new(
        BasinHoppingOptions {
            seed: 7,
            ..BasinHoppingOptions::default()
        },
        tight(),
    )
    .unwrap();
    let first = hopper
        .minimize(&mut planted, &[[-0.35, -0.45]], &bounds)
        .unwrap();
    let second = hopper
        .minimize(&mut planted, &[[-0.35, -0.45]], &bounds)
        .unwrap();
    assert_eq!(first, a);
    assert_eq!(second, a);
    // Other seeds walk other paths.
    assert!((8..12).any(|s| {
        let c = run(s);
        c.evaluations != a.evaluations || c.accepted != a.accepted || c.x != a.x
    }));
}

#[test]
fn f_tol_stops_early() {
    let bounds = planted_bounds();
    let x0 = [[-0.35, -0.45]];
    let full = BasinHopping::new(BasinHoppingOptions::default(), tight())
        .unwrap()
        .minimize(&mut planted, &x0, &bounds)
        .unwrap();
    let options = BasinHoppingOptions {
        f_tol: -0.5,
        ..BasinHoppingOptions::default()
    };
    let early = BasinHopping::new(options, tight())
        .unwrap()
        .minimize(&mut planted, &x0, &bounds)
        .unwrap();
    assert_eq!(early.stop, HoppingStop::Tolerance);
    assert!(early.f <= -0.5);
    assert!(
        early.iterations < full.iterations,
        "{} hops",
        early.iterations
    );
    assert!(early.evaluations < full.evaluations);

    // Already below the tolerance after the first local minimisation: no hop at all.
    let mut bowl = |x: &[f64; 2], g: &mut [f64; 2]| {
        g[0] = 2.0 * x[0];
        g[1] = 2.0 * x[1];
        x[0] * x[0] + x[1] * x[1]
    };
    let options = BasinHoppingOptions {
        f_tol: 1e-20,
        ..BasinHoppingOptions::default()
    };
    let r = BasinHopping::new(options, tight())
        .unwrap()
        .minimize(&mut bowl, &[[0.3, -0.2]], &bounds)
        .unwrap();
    assert_eq!(
        (r.iterations, r.local_minimizations, r.stop),
        (0, 1, HoppingStop::Tolerance)
    );
    assert!(r.f <= 1e-20);
}

#[test]
fn niter_success_stops_after_hops_without_improvement() {
    let bounds = planted_bounds();
    let options = BasinHoppingOptions {
        niter_success: Some(5),
        niter: 1000,
        ..BasinHoppingOptions::default()
    };
    let r = BasinHopping::new(options, tight())
        .unwrap()
        .minimize(&mut planted, &[[0.27, 0.22]], &bounds)
        .unwrap();
    assert_eq!(r.stop, HoppingStop::NoImprovement);
    assert!(
        r.iterations >= 6 && r.iterations < 1000,
        "{} hops",
        r.iterations
    );
    assert!(in_global_basin(&r.x));
}

/// A local minimiser whose every call finds a minimum 0.1 % lower than the last: a search
/// creeping along a boundary it cannot cross.
struct Creeping {
    f: f64,
}

impl<O> LocalMinimizer<O, 2> for Creeping {
    fn minimize_to(&mut self, _: &mut O, x0: &[f64; 2], _: &Bounds<2>, _: f64) -> LocalMinimum<2> {
        self.f *= 0.999;
        LocalMinimum {
            x: *x0,
            f: self.f,
            iterations: 1,
            evaluations: 1,
            termination: Termination::ProjectedGradient,
        }
    }
}

#[test]
fn gains_below_the_relative_threshold_do_not_restart_the_stall_count() {
    let bounds = planted_bounds();
    let run = |min_relative_improvement: f64| {
        let options = BasinHoppingOptions {
            niter_success: Some(5),
            min_relative_improvement,
            niter: 100,
            ..BasinHoppingOptions::default()
        };
        BasinHopping::with_local(options, Creeping { f: 1.0 })
            .unwrap()
            .minimize(&mut planted, &[[0.0, 0.0]], &bounds)
            .unwrap()
    };
    // SciPy's rule: every 0.1 % gain is a new best, so all hops run.
    let every_gain = run(0.0);
    assert_eq!(
        (every_gain.stop, every_gain.iterations),
        (HoppingStop::Iterations, 100)
    );
    // With a 1 % threshold the gains do not count: 5 hops without progress, then the 6th stops.
    let threshold = run(0.01);
    assert_eq!(
        (threshold.stop, threshold.iterations),
        (HoppingStop::NoImprovement, 6)
    );
    // The small gains are still kept as the best.
    assert_eq!(threshold.f, 0.999f64.powi(7));
    assert!(BasinHopping::<2, Creeping>::with_local(
        BasinHoppingOptions {
            min_relative_improvement: 1.0,
            ..BasinHoppingOptions::default()
        },
        Creeping { f: 1.0 }
    )
    .is_err());
}

#[test]
fn the_best_of_several_starts_seeds_the_walk() {
    let bounds = planted_bounds();
    // No hops and no uphill moves: the answer is the best start's local minimum.
    let options = BasinHoppingOptions {
        niter: 0,
        temperature: 0.0,
        ..BasinHoppingOptions::default()
    };
    let r = BasinHopping::new(options, tight())
        .unwrap()
        .minimize(
            &mut planted,
            &[[-0.35, -0.45], [0.22, 0.3], [0.9, -0.9]],
            &bounds,
        )
        .unwrap();
    assert_eq!((r.iterations, r.local_minimizations), (0, 3));
    assert!(in_global_basin(&r.x), "{:?}", r.x);
}

/// A local minimiser that records every result of the one it wraps.
struct Recording {
    inner: Lbfgsb<2>,
    results: Vec<LocalMinimum<2>>,
}

impl<O: Objective<2>> LocalMinimizer<O, 2> for Recording {
    fn minimize_to(
        &mut self,
        objective: &mut O,
        x0: &[f64; 2],
        bounds: &Bounds<2>,
        f_target: f64,
    ) -> LocalMinimum<2> {
        let m = self.inner.minimize_to(objective, x0, bounds, f_target);
        self.results.push(m);
        m
    }
}

#[test]
fn at_zero_temperature_the_walk_never_climbs() {
    let bounds = planted_bounds();
    let options = BasinHoppingOptions {
        temperature: 0.0,
        niter: 60,
        seed: 3,
        ..BasinHoppingOptions::default()
    };
    let recording = Recording {
        inner: Lbfgsb::new(tight()).unwrap(),
        results: Vec::new(),
    };
    let mut hopper = BasinHopping::with_local(options, recording).unwrap();
    let r = hopper
        .minimize(&mut planted, &[[-0.35, -0.45]], &bounds)
        .unwrap();
    let results = &hopper.local().results;
    assert_eq!(results.len(), r.local_minimizations);
    // Replay: with T = 0 exactly the candidates not above the current minimum are accepted.
    let mut current = results[0].f;
    let mut accepted = 0;
    for m in &results[1..] {
        if m.f <= current {
            current = m.f;
            accepted += 1;
        }
    }
    assert_eq!(accepted, r.accepted);
    let best = results.iter().map(|m| m.f).fold(f64::INFINITY, f64::min);
    assert_eq!(best, r.f);
    assert_eq!(
        r.evaluations,
        results.iter().map(|m| m.evaluations).sum::<usize>()
    );

    // A hot walk accepts nearly everything (rises here are below 1, exp(-1/10) > 0.9).
    let hot = BasinHopping::new(
        BasinHoppingOptions {
            temperature: 10.0,
            ..options
        },
        tight(),
    )
    .unwrap()
    .minimize(&mut planted, &[[-0.35, -0.45]], &bounds)
    .unwrap();
    assert!(hot.accepted >= 50, "hot walk accepted {}", hot.accepted);
}
