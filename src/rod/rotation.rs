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
//! rod's vector loops and the scalar fallbacks evaluate the very same formulas.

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
    let a = c(1.0) + t * (c(-1.0 / 6.0) + t * (c(1.0 / 120.0) + t * c(-1.0 / 5040.0)));
    let b = c(0.5) + t * (c(-1.0 / 24.0) + t * (c(1.0 / 720.0) + t * c(-1.0 / 40320.0)));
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

/// exp(-[phi]x) = I - a [phi]x + b [phi]x^2, row-major, from given (a, b).
#[inline(always)]
pub fn rotation_from_coefficients<T: Real>(phi: [T; 3], a: T, b: T) -> [T; 9] {
    let [p0, p1, p2] = phi;
    let one = T::splat(1.0);
    [
        one - b * (p1 * p1 + p2 * p2),
        a * p2 + b * p0 * p1,
        -a * p1 + b * p0 * p2,
        -a * p2 + b * p0 * p1,
        one - b * (p0 * p0 + p2 * p2),
        a * p0 + b * p1 * p2,
        a * p1 + b * p0 * p2,
        -a * p0 + b * p1 * p2,
        one - b * (p0 * p0 + p1 * p1),
    ]
}

/// The 3x3 rotation exp(-[phi]x), row-major.
#[inline(always)]
pub fn exp_rotation(phi: [f64; 3]) -> [f64; 9] {
    let (a, b) = exp_coefficients(phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]);
    rotation_from_coefficients(phi, a, b)
}

/// The skew part s = (P21 - P12, P02 - P20, P10 - P01) and 1 + cos(theta) = (1 + tr P) / 2
/// of P = next prev^T, for two director frames given as rows.
#[inline(always)]
pub fn relative_rotation_parts<T: Real>(prev: &[T; 9], next: &[T; 9]) -> ([T; 3], T) {
    let row = |m: &[T; 9], r: usize| [m[3 * r], m[3 * r + 1], m[3 * r + 2]];
    let dot = |a: [T; 3], b: [T; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (n0, n1, n2) = (row(next, 0), row(next, 1), row(next, 2));
    let (p0, p1, p2) = (row(prev, 0), row(prev, 1), row(prev, 2));
    let s = [
        dot(n2, p1) - dot(n1, p2),
        dot(n0, p2) - dot(n2, p0),
        dot(n1, p0) - dot(n0, p1),
    ];
    (
        s,
        T::splat(0.5) * (T::splat(1.0) + dot(n0, p0) + dot(n1, p1) + dot(n2, p2)),
    )
}

/// The series part of the inverse: with u = tan^2(theta/2) = s^2 / (4 (1 + cos)^2),
/// phi = -s / (1 + cos) * atan(t)/t and atan(t)/t = sum (-u)^k / (2k + 1).
/// Takes 1 / (1 + cos) (callers often get it together with other reciprocals).
/// Returns (phi, u); phi is exact to f64 when u < [`LOG_SERIES_LIMIT`]. Branch-free.
#[inline(always)]
pub fn relative_rotation_series<T: Real>(s: [T; 3], inv_one_plus_cos: T) -> ([T; 3], T) {
    let c = T::splat;
    let inv = inv_one_plus_cos;
    let u = c(0.25) * (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]) * inv * inv;
    let atan_over_t = c(1.0)
        - u * (c(1.0 / 3.0)
            - u * (c(1.0 / 5.0)
                - u * (c(1.0 / 7.0)
                    - u * (c(1.0 / 9.0)
                        - u * (c(1.0 / 11.0) - u * (c(1.0 / 13.0) - u * c(1.0 / 15.0)))))));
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

/// Row-major product a * b.
#[inline(always)]
pub fn mat_mul<T: Real>(a: &[T; 9], b: &[T; 9]) -> [T; 9] {
    let entry =
        |r: usize, c: usize| a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn positive_phi_about_d1_turns_d3_toward_plus_y() {
        // The rest frame: d1 = x, d2 = -y, d3 = -z. A small positive turn about d1 moves d3 to +y.
        let rest = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];
        let turned = mat_mul(&exp_rotation([0.1, 0.0, 0.0]), &rest);
        assert!(turned[7] > 0.09, "d3 = {:?}", &turned[6..9]);
    }
}
