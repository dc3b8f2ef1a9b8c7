//! Rotations of director frames: the exponential map (Rodrigues) and its inverse.
//!
//! Directors are stored as the rows of Q (lab to element frame). An element turning with
//! angular velocity w (element frame) obeys dQ/dt = -[w]x Q, so over a time h its frame
//! becomes exp(-[phi]x) Q with phi = h w. Written with a = sin(theta)/theta and
//! b = (1 - cos(theta))/theta^2 (theta = |phi|):
//!
//! exp(-[phi]x) = I - a [phi]x + b [phi]x^2.
//!
//! The inverse ([`relative_rotation_vector`]) gives the phi with Q_next = exp(-[phi]x) Q_prev,
//! which divided by the rest Voronoi length is the curvature-twist vector kappa.
//!
//! Both are evaluated without trigonometric calls for the small angles of a time step or of
//! neighbouring elements, with series truncated far below f64 resolution, and fall back to
//! the closed forms for larger angles. The series are generic over [`Real`] so that the
//! rod's vector loops and the scalar fallbacks evaluate the very same formulas, with fused
//! multiply-adds (one rounding per a * b + c, the same on every platform).

use super::lanes::Real;

/// Below this theta^2 the series of a and b are exact to f64 (truncation < theta^8 / 9!,
/// under 3e-18). A time step turns an element by far less: at most theta^2 ~ 1e-6 over the
/// corners of the paper's actuation box.
pub const EXP_SERIES_LIMIT: f64 = 1e-3;
/// Below this tan^2(theta/2) the atan series is exact to f64 (truncation < 0.01^8 / 17).
pub const LOG_SERIES_LIMIT: f64 = 1e-2;

/// (a, b) = (sin(theta)/theta, (1 - cos(theta))/theta^2) by their series in theta^2 (four
/// terms, Horner form); exact to f64 below [`EXP_SERIES_LIMIT`]. Branch-free, so loops over
/// elements vectorise.
#[inline(always)]
pub fn exp_coefficients_series<T: Real>(theta2: T) -> (T, T) {
    // Multiplications by constant coefficients: divisions would dominate the step.
    let t = theta2;
    let c = T::splat;
    let a = t.mul_add(
        t.mul_add(t.mul_add(c(-1.0 / 5040.0), c(1.0 / 120.0)), c(-1.0 / 6.0)),
        c(1.0),
    );
    let b = t.mul_add(
        t.mul_add(t.mul_add(c(-1.0 / 40320.0), c(1.0 / 720.0)), c(-1.0 / 24.0)),
        c(0.5),
    );
    (a, b)
}

/// (a, b) for any theta^2, by the series when it is exact and the closed forms otherwise.
#[inline(always)]
pub fn exp_coefficients(theta2: f64) -> (f64, f64) {
    if theta2 < EXP_SERIES_LIMIT {
        exp_coefficients_series(theta2)
    } else {
        let theta = theta2.sqrt();
        let (s, c) = theta.sin_cos();
        (s / theta, (1.0 - c) / theta2)
    }
}

/// exp(-[phi]x) - I = -a [phi]x + b [phi]x^2, row-major, from given (a, b) and
/// theta^2 = |phi|^2. Kept apart from I so that a turn adds a small correction to the frame.
#[inline(always)]
pub fn rotation_increment<T: Real>(phi: [T; 3], theta2: T, a: T, b: T) -> [T; 9] {
    let [p0, p1, p2] = phi;
    // [phi]x^2 = phi phi^T - theta^2 I.
    let (bp0, bp1) = (b * p0, b * p1);
    let (b01, b02, b12) = (bp0 * p1, bp0 * p2, bp1 * p2);
    let diagonal = |p: T| b * p.mul_add(p, -theta2);
    [
        diagonal(p0),
        a.mul_add(p2, b01),
        (-a).mul_add(p1, b02),
        (-a).mul_add(p2, b01),
        diagonal(p1),
        a.mul_add(p0, b12),
        a.mul_add(p1, b02),
        (-a).mul_add(p0, b12),
        diagonal(p2),
    ]
}

/// The frame q (rows) turned by the rotation I + `increment`: q + increment q.
#[inline(always)]
pub fn turned<T: Real>(increment: &[T; 9], q: &[T; 9]) -> [T; 9] {
    let a = increment;
    let entry = |r: usize, c: usize| {
        a[3 * r + 2].mul_add(
            q[6 + c],
            a[3 * r + 1].mul_add(q[3 + c], a[3 * r].mul_add(q[c], q[3 * r + c])),
        )
    };
    [
        entry(0, 0),
        entry(0, 1),
        entry(0, 2),
        entry(1, 0),
        entry(1, 1),
        entry(1, 2),
        entry(2, 0),
        entry(2, 1),
        entry(2, 2),
    ]
}

/// exp(-[phi]x) - I for any phi.
#[inline(always)]
pub fn exp_increment(phi: [f64; 3]) -> [f64; 9] {
    let theta2 = dot(phi, phi);
    let (a, b) = exp_coefficients(theta2);
    rotation_increment(phi, theta2, a, b)
}

/// The frame q (rows) turned by exp(-[phi]x), for any phi.
#[inline(always)]
pub fn turn(phi: [f64; 3], q: &[f64; 9]) -> [f64; 9] {
    turned(&exp_increment(phi), q)
}

/// The 3x3 rotation exp(-[phi]x), row-major.
#[inline(always)]
pub fn exp_rotation(phi: [f64; 3]) -> [f64; 9] {
    let mut r = exp_increment(phi);
    for k in [0, 4, 8] {
        r[k] += 1.0;
    }
    r
}

/// a . b, by fused multiply-adds.
#[inline(always)]
pub fn dot<T: Real>(a: [T; 3], b: [T; 3]) -> T {
    dot_plus(a, b, a[0] * b[0], 1)
}

/// a . b + c (terms from `from` on, the earlier ones already in c), fused.
#[inline(always)]
fn dot_plus<T: Real>(a: [T; 3], b: [T; 3], c: T, from: usize) -> T {
    let mut sum = c;
    for k in from..3 {
        sum = a[k].mul_add(b[k], sum);
    }
    sum
}

/// The skew part s = (P21 - P12, P02 - P20, P10 - P01) and 1 + cos(theta) = (1 + tr P) / 2
/// of P = next prev^T, for two director frames given as rows.
#[inline(always)]
pub fn relative_rotation_parts<T: Real>(prev: &[T; 9], next: &[T; 9]) -> ([T; 3], T) {
    let row = |m: &[T; 9], r: usize| [m[3 * r], m[3 * r + 1], m[3 * r + 2]];
    let (n0, n1, n2) = (row(next, 0), row(next, 1), row(next, 2));
    let (p0, p1, p2) = (row(prev, 0), row(prev, 1), row(prev, 2));
    let s = [
        dot_plus(n2, p1, -dot(n1, p2), 0),
        dot_plus(n0, p2, -dot(n2, p0), 0),
        dot_plus(n1, p0, -dot(n0, p1), 0),
    ];
    let trace_plus_one = dot_plus(
        n2,
        p2,
        dot_plus(n1, p1, dot_plus(n0, p0, T::splat(1.0), 0), 0),
        0,
    );
    (s, T::splat(0.5) * trace_plus_one)
}

/// The series part of the inverse: with u = tan^2(theta/2) = s^2 / (4 (1 + cos)^2),
/// phi = -s / (1 + cos) * atan(t)/t and atan(t)/t = sum (-u)^k / (2k + 1).
/// Takes 1 / (1 + cos) (callers often get it together with other reciprocals).
/// Returns (phi, u); phi is exact to f64 when u < [`LOG_SERIES_LIMIT`]. Branch-free.
#[inline(always)]
pub fn relative_rotation_series<T: Real>(s: [T; 3], inv_one_plus_cos: T) -> ([T; 3], T) {
    let c = T::splat;
    let inv = inv_one_plus_cos;
    let u = c(0.25) * dot(s, s) * inv * inv;
    // Horner from the highest term: x_k = 1 / (2k + 1) - u x_(k+1).
    let atan_over_t = [
        1.0 / 13.0,
        1.0 / 11.0,
        1.0 / 9.0,
        1.0 / 7.0,
        1.0 / 5.0,
        1.0 / 3.0,
        1.0,
    ]
    .into_iter()
    .fold(c(1.0 / 15.0), |x, coefficient| {
        (-u).mul_add(x, c(coefficient))
    });
    let f = -atan_over_t * inv;
    ([f * s[0], f * s[1], f * s[2]], u)
}

/// The inverse for any angle, from the closed form theta = atan2(sin, cos).
#[inline(always)]
pub fn relative_rotation_exact(s: [f64; 3], one_plus_cos: f64) -> [f64; 3] {
    let sin = 0.5 * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    if sin == 0.0 {
        return [0.0; 3];
    }
    let theta = sin.atan2(one_plus_cos - 1.0);
    let f = -theta / (2.0 * sin);
    [f * s[0], f * s[1], f * s[2]]
}

/// The rotation vector phi with `next = exp(-[phi]x) prev` for two director frames (rows).
#[inline(always)]
pub fn relative_rotation_vector(prev: &[f64; 9], next: &[f64; 9]) -> [f64; 3] {
    let (s, one_plus_cos) = relative_rotation_parts(prev, next);
    let (phi, u) = relative_rotation_series(s, 1.0 / one_plus_cos);
    if one_plus_cos > 0.5 && u < LOG_SERIES_LIMIT {
        phi
    } else {
        relative_rotation_exact(s, one_plus_cos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row-major product a * b.
    fn mat_mul<T: Real>(a: &[T; 9], b: &[T; 9]) -> [T; 9] {
        let entry = |r: usize, c: usize| {
            a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c]
        };
        [
            entry(0, 0),
            entry(0, 1),
            entry(0, 2),
            entry(1, 0),
            entry(1, 1),
            entry(1, 2),
            entry(2, 0),
            entry(2, 1),
            entry(2, 2),
        ]
    }

    fn reference_exp(phi: [f64; 3]) -> [f64; 9] {
        let theta = (phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]).sqrt();
        let (a, b) = if theta == 0.0 {
            (1.0, 0.5)
        } else {
            (theta.sin() / theta, (1.0 - theta.cos()) / (theta * theta))
        };
        let [p0, p1, p2] = phi;
        [
            1.0 - b * (p1 * p1 + p2 * p2),
            a * p2 + b * p0 * p1,
            -a * p1 + b * p0 * p2,
            -a * p2 + b * p0 * p1,
            1.0 - b * (p0 * p0 + p2 * p2),
            a * p0 + b * p1 * p2,
            a * p1 + b * p0 * p2,
            -a * p0 + b * p1 * p2,
            1.0 - b * (p0 * p0 + p1 * p1),
        ]
    }

    #[test]
    fn series_match_closed_forms_across_the_switch() {
        for &theta in &[1e-6, 1e-3, 0.02, 0.0316, 0.0317, 0.3, 1.0] {
            let phi = [theta * 0.6, -theta * 0.8, 0.0];
            let (ours, exact) = (exp_rotation(phi), reference_exp(phi));
            for k in 0..9 {
                assert!(
                    (ours[k] - exact[k]).abs() < 1e-15,
                    "theta {theta} entry {k}"
                );
            }
        }
    }

    #[test]
    fn log_inverts_exp() {
        let base = exp_rotation([0.3, -0.2, 0.9]);
        for &theta in &[0.0, 1e-7, 1e-3, 0.2, 0.58, 0.6, 1.5, 2.5, 3.0] {
            let phi = [theta * 2.0 / 3.0, theta / 3.0, -theta * 2.0 / 3.0];
            let next = mat_mul(&exp_rotation(phi), &base);
            let back = relative_rotation_vector(&base, &next);
            for k in 0..3 {
                assert!(
                    (back[k] - phi[k]).abs() < 1e-13 * (1.0 + theta),
                    "theta {theta}: {back:?} vs {phi:?}"
                );
            }
        }
    }

    #[test]
    fn turning_a_frame_is_multiplying_by_the_rotation() {
        let base = exp_rotation([0.3, -0.2, 0.9]);
        for &theta in &[0.0, 1e-4, 0.0316, 0.0317, 0.5, 2.0] {
            let phi = [theta * 2.0 / 3.0, -theta / 3.0, theta * 2.0 / 3.0];
            let (ours, product) = (turn(phi, &base), mat_mul(&exp_rotation(phi), &base));
            for k in 0..9 {
                assert!(
                    (ours[k] - product[k]).abs() < 1e-15,
                    "theta {theta} entry {k}: {} vs {}",
                    ours[k],
                    product[k]
                );
            }
        }
    }

    #[test]
    fn positive_phi_about_d1_turns_d3_toward_plus_y() {
        // The rest frame: d1 = x, d2 = -y, d3 = -z. A small positive turn about d1 moves d3 to +y.
        let rest = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];
        let turned = mat_mul(&exp_rotation([0.1, 0.0, 0.0]), &rest);
        assert!(turned[7] > 0.09, "d3 = {:?}", &turned[6..9]);
    }
}
