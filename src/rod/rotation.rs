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
//! the closed forms for larger angles.

/// Below this theta^2 the series of a and b are exact to f64 (truncation < theta^12 / 13!).
const EXP_SERIES_LIMIT: f64 = 1e-2;
/// Below this tan^2(theta/2) the atan series is exact to f64 (truncation < 0.09^18 / 37).
const LOG_SERIES_LIMIT: f64 = 0.09;

/// (a, b) = (sin(theta)/theta, (1 - cos(theta))/theta^2) from theta^2.
#[inline(always)]
pub fn exp_coefficients(theta2: f64) -> (f64, f64) {
    if theta2 < EXP_SERIES_LIMIT {
        let t = theta2;
        let a = 1.0
            - t / 6.0 * (1.0 - t / 20.0 * (1.0 - t / 42.0 * (1.0 - t / 72.0 * (1.0 - t / 110.0))));
        let b = 0.5
            * (1.0
                - t / 12.0
                    * (1.0 - t / 30.0 * (1.0 - t / 56.0 * (1.0 - t / 90.0 * (1.0 - t / 132.0)))));
        (a, b)
    } else {
        let theta = theta2.sqrt();
        let (s, c) = theta.sin_cos();
        (s / theta, (1.0 - c) / theta2)
    }
}

/// The 3x3 rotation exp(-[phi]x), row-major.
#[inline(always)]
pub fn exp_rotation(phi: [f64; 3]) -> [f64; 9] {
    let [p0, p1, p2] = phi;
    let (a, b) = exp_coefficients(p0 * p0 + p1 * p1 + p2 * p2);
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

/// atan(t)/t from u = t^2: the alternating series sum (-u)^k / (2k + 1) for small u.
#[inline(always)]
fn atan_over_t(u: f64) -> f64 {
    if u < LOG_SERIES_LIMIT {
        // Horner from the highest kept term, k = 17.
        let mut acc = 1.0 / 35.0;
        let mut k = 17;
        while k > 0 {
            k -= 1;
            acc = 1.0 / (2 * k + 1) as f64 - u * acc;
        }
        acc
    } else {
        let t = u.sqrt();
        t.atan() / t
    }
}

/// The rotation vector phi with `next = exp(-[phi]x) prev` for two director frames (rows).
///
/// From P = next prev^T: its skew part s = (P21 - P12, P02 - P20, P10 - P01) = -2 sin(theta) u
/// and 1 + cos(theta) = (1 + tr P) / 2, so with t = tan(theta/2) = sin(theta)/(1 + cos(theta)),
/// phi = theta u = -s / (1 + cos(theta)) * atan(t) / t.
#[inline(always)]
pub fn relative_rotation_vector(prev: &[f64; 9], next: &[f64; 9]) -> [f64; 3] {
    let row = |m: &[f64; 9], r: usize| [m[3 * r], m[3 * r + 1], m[3 * r + 2]];
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let (n0, n1, n2) = (row(next, 0), row(next, 1), row(next, 2));
    let (p0, p1, p2) = (row(prev, 0), row(prev, 1), row(prev, 2));
    let s = [
        dot(n2, p1) - dot(n1, p2),
        dot(n0, p2) - dot(n2, p0),
        dot(n1, p0) - dot(n0, p1),
    ];
    let one_plus_cos = 0.5 * (1.0 + dot(n0, p0) + dot(n1, p1) + dot(n2, p2));
    relative_rotation_from_parts(s, one_plus_cos)
}

/// [`relative_rotation_vector`] from the skew part s and 1 + cos(theta).
#[inline(always)]
pub fn relative_rotation_from_parts(s: [f64; 3], one_plus_cos: f64) -> [f64; 3] {
    let s2 = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
    if one_plus_cos > 0.5 {
        let u = 0.25 * s2 / (one_plus_cos * one_plus_cos);
        let f = -atan_over_t(u) / one_plus_cos;
        [f * s[0], f * s[1], f * s[2]]
    } else {
        // Beyond a right angle between neighbours: theta = atan2(sin, cos) directly.
        let sin = 0.5 * s2.sqrt();
        if sin == 0.0 {
            return [0.0; 3];
        }
        let theta = sin.atan2(one_plus_cos - 1.0);
        let f = -theta / (2.0 * sin);
        [f * s[0], f * s[1], f * s[2]]
    }
}

/// Row-major product a * b.
#[inline(always)]
pub fn mat_mul(a: &[f64; 9], b: &[f64; 9]) -> [f64; 9] {
    let mut out = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            out[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
        }
    }
    out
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
        for &theta in &[1e-6, 1e-3, 0.05, 0.0999, 0.1001, 0.3, 1.0] {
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
