//! The loops of one rod step, each a function of plain slices.
//!
//! Every output is a `&mut` slice parameter, which the compiler knows aliases nothing
//! else, so each loop vectorises without run-time overlap checks. The maths of each loop
//! is documented on [`super::Rod::step`].

#![allow(clippy::too_many_arguments)]

use super::rotation::{
    exp_coefficients_series, exp_rotation, mat_mul, relative_rotation_parts,
    relative_rotation_series, relative_rotation_vector, rotation_from_coefficients,
    EXP_SERIES_LIMIT, LOG_SERIES_LIMIT,
};

/// Three components, read-only.
pub struct Vec3s<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
}

/// Nine director components (row-major), read-only.
pub type Frames<'a> = [&'a [f64]; 9];

/// x < limit, false for NaN: a NaN takes the exact (and then divergence-reporting) path.
#[inline(always)]
fn below(x: f64, limit: f64) -> bool {
    x < limit
}

/// x += h v.
#[inline(always)]
pub fn drift(x: &mut [f64], v: &[f64], h: f64) {
    for (x, v) in x.iter_mut().zip(v) {
        *x += h * v;
    }
}

/// Constants of the element loop.
pub struct ElementConstants {
    pub element_length_m: f64,
    pub shear_stiffness: [f64; 3],
    pub inertia: [f64; 3],
}

/// Per element: length, dilatation, the shear/stretch force f_e (lab frame) and the
/// element-local torques (shear couple, Lagrangian transport, unsteady dilatation, external).
#[inline(always)]
pub fn element_loads(
    c: &ElementConstants,
    q: Frames<'_>,
    p: Vec3s<'_>,
    v: Vec3s<'_>,
    w: Vec3s<'_>,
    couple_d1: &[f64],
    couple_d2: &[f64],
    length: &mut [f64],
    dilatation: &mut [f64],
    fx: &mut [f64],
    fy: &mut [f64],
    fz: &mut [f64],
    tx: &mut [f64],
    ty: &mut [f64],
    tz: &mut [f64],
) {
    let n = length.len();
    let l_hat = c.element_length_m;
    let inv_l_hat = 1.0 / l_hat;
    let [s0, s1, s2] = c.shear_stiffness;
    let [j0, j1, j2] = c.inertia;
    let q = q.map(|column| &column[..n]);
    let (px, py, pz) = (&p.x[..=n], &p.y[..=n], &p.z[..=n]);
    let (vx, vy, vz) = (&v.x[..=n], &v.y[..=n], &v.z[..=n]);
    let (wx, wy, wz) = (&w.x[..n], &w.y[..n], &w.z[..n]);
    let (couple_d1, couple_d2) = (&couple_d1[..n], &couple_d2[..n]);
    let (dilatation, fx, fy, fz) = (
        &mut dilatation[..n],
        &mut fx[..n],
        &mut fy[..n],
        &mut fz[..n],
    );
    let (tx, ty, tz) = (&mut tx[..n], &mut ty[..n], &mut tz[..n]);
    for e in 0..n {
        let (q0, q1, q2) = (q[0][e], q[1][e], q[2][e]);
        let (q3, q4, q5) = (q[3][e], q[4][e], q[5][e]);
        let (q6, q7, q8) = (q[6][e], q[7][e], q[8][e]);
        let (ex, ey, ez) = (px[e + 1] - px[e], py[e + 1] - py[e], pz[e + 1] - pz[e]);
        let l = (ex * ex + ey * ey + ez * ez).sqrt();
        let dil = l * inv_l_hat;
        length[e] = l;
        dilatation[e] = dil;
        // The edge in the element frame, Q t.
        let (a0, a1, a2) = (
            q0 * ex + q1 * ey + q2 * ez,
            q3 * ex + q4 * ey + q5 * ez,
            q6 * ex + q7 * ey + q8 * ez,
        );
        // n = S sigma, sigma = Q t / l_hat - (0, 0, 1).
        let (n0, n1, n2) = (
            s0 * (a0 * inv_l_hat),
            s1 * (a1 * inv_l_hat),
            s2 * (a2 * inv_l_hat - 1.0),
        );
        let inv_dil = 1.0 / dil;
        fx[e] = (q0 * n0 + q3 * n1 + q6 * n2) * inv_dil;
        fy[e] = (q1 * n0 + q4 * n1 + q7 * n2) * inv_dil;
        fz[e] = (q2 * n0 + q5 * n1 + q8 * n2) * inv_dil;
        // (Q t / l x n) l_hat
        let scale = l_hat / l;
        let (u0, u1, u2) = (a0 * scale, a1 * scale, a2 * scale);
        let mut t0 = u1 * n2 - u2 * n1;
        let mut t1 = u2 * n0 - u0 * n2;
        let mut t2 = u0 * n1 - u1 * n0;
        // (J w / e) x w + (J w / e^2) de/dt, de/dt = t . (v_(e+1) - v_e) / (l l_hat).
        let (w0, w1, w2) = (wx[e], wy[e], wz[e]);
        let (k0, k1, k2) = (j0 * w0 * inv_dil, j1 * w1 * inv_dil, j2 * w2 * inv_dil);
        t0 += k1 * w2 - k2 * w1;
        t1 += k2 * w0 - k0 * w2;
        t2 += k0 * w1 - k1 * w0;
        let (dvx, dvy, dvz) = (vx[e + 1] - vx[e], vy[e + 1] - vy[e], vz[e + 1] - vz[e]);
        let rate = (ex * dvx + ey * dvy + ez * dvz) / (l * l_hat) * inv_dil;
        tx[e] = t0 + k0 * rate + couple_d1[e];
        ty[e] = t1 + k1 * rate + couple_d2[e];
        tz[e] = t2 + k2 * rate;
    }
}

/// Per Voronoi region: the rotation vector phi_j with Q_(j+1) = exp(-[phi]x) Q_j
/// (kappa_j = phi_j / D_hat). Branch-free by the series; large angles are redone exactly.
#[inline(always)]
pub fn neighbour_rotations(q: Frames<'_>, kx: &mut [f64], ky: &mut [f64], kz: &mut [f64]) {
    let m = kx.len();
    let q = q.map(|column| &column[..=m]);
    let (ky, kz) = (&mut ky[..m], &mut kz[..m]);
    let mut any_large = false;
    for j in 0..m {
        let prev: [f64; 9] = std::array::from_fn(|k| q[k][j]);
        let next: [f64; 9] = std::array::from_fn(|k| q[k][j + 1]);
        let (s, one_plus_cos) = relative_rotation_parts(&prev, &next);
        let (phi, u) = relative_rotation_series(s, one_plus_cos);
        any_large |= !(below(u, LOG_SERIES_LIMIT) && below(0.5, one_plus_cos));
        kx[j] = phi[0];
        ky[j] = phi[1];
        kz[j] = phi[2];
    }
    if any_large {
        for j in 0..m {
            let prev: [f64; 9] = std::array::from_fn(|k| q[k][j]);
            let next: [f64; 9] = std::array::from_fn(|k| q[k][j + 1]);
            [kx[j], ky[j], kz[j]] = relative_rotation_vector(&prev, &next);
        }
    }
}

/// Per Voronoi region: tau = B kappa, and the two bending terms before they are spread onto
/// elements: d = tau / eps^3 and a = (kappa x tau) D_hat / eps^3 / 2.
#[inline(always)]
pub fn bending_terms(
    element_length_m: f64,
    bend_stiffness: [f64; 3],
    phi: Vec3s<'_>,
    length: &[f64],
    dx: &mut [f64],
    dy: &mut [f64],
    dz: &mut [f64],
    ax: &mut [f64],
    ay: &mut [f64],
    az: &mut [f64],
) {
    let m = dx.len();
    let l_hat = element_length_m;
    let inv_l_hat = 1.0 / l_hat;
    let [b0, b1, b2] = bend_stiffness;
    let (px, py, pz) = (&phi.x[..m], &phi.y[..m], &phi.z[..m]);
    let length = &length[..=m];
    let (dy, dz, ax, ay, az) = (
        &mut dy[..m],
        &mut dz[..m],
        &mut ax[..m],
        &mut ay[..m],
        &mut az[..m],
    );
    for j in 0..m {
        let (k0, k1, k2) = (px[j] * inv_l_hat, py[j] * inv_l_hat, pz[j] * inv_l_hat);
        let (c0, c1, c2) = (b0 * k0, b1 * k1, b2 * k2);
        let eps = 0.5 * (length[j] + length[j + 1]) * inv_l_hat;
        let inv_eps3 = 1.0 / (eps * eps * eps);
        dx[j] = c0 * inv_eps3;
        dy[j] = c1 * inv_eps3;
        dz[j] = c2 * inv_eps3;
        let g = 0.5 * l_hat * inv_eps3;
        ax[j] = (k1 * c2 - k2 * c1) * g;
        ay[j] = (k2 * c0 - k0 * c2) * g;
        az[j] = (k0 * c1 - k1 * c0) * g;
    }
}

/// Spreads Voronoi values onto the n elements: t_e += (d_e - d_(e-1)) + (a_e + a_(e-1)),
/// with zero beyond the ends (the difference Delta and the two-point average).
#[inline(always)]
pub fn spread_onto_elements(d: &[f64], a: &[f64], t: &mut [f64]) {
    let m = d.len();
    let (a, t) = (&a[..m], &mut t[..=m]);
    t[0] += d[0] + a[0];
    for e in 1..m {
        t[e] += (d[e] - d[e - 1]) + (a[e] + a[e - 1]);
    }
    t[m] += -d[m - 1] + a[m - 1];
}

/// w += dt e J^-1 T, then damped; element 0 is clamped at rest. Returns whether all are finite.
#[inline(always)]
pub fn kick_elements(
    step_over_inertia: [f64; 3],
    damping: f64,
    dilatation: &[f64],
    t: Vec3s<'_>,
    wx: &mut [f64],
    wy: &mut [f64],
    wz: &mut [f64],
) -> bool {
    let n = wx.len();
    let (dilatation, tx, ty, tz) = (&dilatation[..n], &t.x[..n], &t.y[..n], &t.z[..n]);
    let (wy, wz) = (&mut wy[..n], &mut wz[..n]);
    let [i0, i1, i2] = step_over_inertia;
    let mut finite = true;
    for e in 1..n {
        let d = dilatation[e];
        wx[e] = (wx[e] + i0 * d * tx[e]) * damping;
        wy[e] = (wy[e] + i1 * d * ty[e]) * damping;
        wz[e] = (wz[e] + i2 * d * tz[e]) * damping;
        finite &= (wx[e] + wy[e] + wz[e]).is_finite();
    }
    wx[0] = 0.0;
    wy[0] = 0.0;
    wz[0] = 0.0;
    finite
}

/// v += dt (F + gravity) / m with F_i = f_i - f_(i-1), then damped; node 0 is clamped.
/// Returns whether all are finite.
#[inline(always)]
pub fn kick_nodes(
    step_over_mass: &[f64],
    gravity_step: f64,
    damping: f64,
    f: Vec3s<'_>,
    vx: &mut [f64],
    vy: &mut [f64],
    vz: &mut [f64],
) -> bool {
    let n = f.x.len();
    let (fx, fy, fz) = (&f.x[..n], &f.y[..n], &f.z[..n]);
    let (vx, vy, vz, step) = (
        &mut vx[..=n],
        &mut vy[..=n],
        &mut vz[..=n],
        &step_over_mass[..=n],
    );
    let mut finite = true;
    for i in 1..n {
        vx[i] = (vx[i] + step[i] * (fx[i] - fx[i - 1])) * damping;
        vy[i] = (vy[i] + step[i] * (fy[i] - fy[i - 1])) * damping;
        vz[i] = (vz[i] + step[i] * (fz[i] - fz[i - 1]) - gravity_step) * damping;
        finite &= (vx[i] + vy[i] + vz[i]).is_finite();
    }
    vx[n] = (vx[n] - step[n] * fx[n - 1]) * damping;
    vy[n] = (vy[n] - step[n] * fy[n - 1]) * damping;
    vz[n] = (vz[n] - step[n] * fz[n - 1] - gravity_step) * damping;
    finite &= (vx[n] + vy[n] + vz[n]).is_finite();
    vx[0] = 0.0;
    vy[0] = 0.0;
    vz[0] = 0.0;
    finite
}

/// Q_e = exp(-[w_e h]x) Q_e for elements 1.. (element 0 is clamped). Branch-free by the
/// series; a turn too large for it (|w| h >= 0.1) is redone exactly.
#[inline(always)]
pub fn turn_directors(
    h: f64,
    w: Vec3s<'_>,
    q0: &mut [f64],
    q1: &mut [f64],
    q2: &mut [f64],
    q3: &mut [f64],
    q4: &mut [f64],
    q5: &mut [f64],
    q6: &mut [f64],
    q7: &mut [f64],
    q8: &mut [f64],
) {
    let n = q0.len();
    let (wx, wy, wz) = (&w.x[..n], &w.y[..n], &w.z[..n]);
    let mut q = [q0, q1, q2, q3, q4, q5, q6, q7, q8];
    for column in q.iter_mut() {
        *column = &mut std::mem::take(column)[..n];
    }
    let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = q;
    let mut any_large = false;
    for e in 1..n {
        let phi = [h * wx[e], h * wy[e], h * wz[e]];
        let theta2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2];
        any_large |= !below(theta2, EXP_SERIES_LIMIT);
        let (a, b) = exp_coefficients_series(theta2);
        let r = rotation_from_coefficients(phi, a, b);
        let old = [
            q0[e], q1[e], q2[e], q3[e], q4[e], q5[e], q6[e], q7[e], q8[e],
        ];
        // A large turn keeps the old frame here and is redone below.
        let small = theta2 < EXP_SERIES_LIMIT;
        let new = mat_mul(&r, &old).map(|value| value);
        let pick = |k: usize| if small { new[k] } else { old[k] };
        [
            q0[e], q1[e], q2[e], q3[e], q4[e], q5[e], q6[e], q7[e], q8[e],
        ] = std::array::from_fn(pick);
    }
    if any_large {
        for e in 1..n {
            let phi = [h * wx[e], h * wy[e], h * wz[e]];
            if !below(
                phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2],
                EXP_SERIES_LIMIT,
            ) {
                let old = [
                    q0[e], q1[e], q2[e], q3[e], q4[e], q5[e], q6[e], q7[e], q8[e],
                ];
                let new = mat_mul(&exp_rotation(phi), &old);
                [
                    q0[e], q1[e], q2[e], q3[e], q4[e], q5[e], q6[e], q7[e], q8[e],
                ] = new;
            }
        }
    }
}
