//! The loops of one rod step, each a function of plain slices.
//!
//! Every loop runs over whole chunks of `W` entries (`chunks` of them, covering the
//! n + 1 nodes) as [`Lanes<W>`] values: the rod's arrays are padded so that no loop has a scalar
//! remainder, and each operation is one vector instruction. Padding entries are kept inert
//! (zero velocities, rest frames, zero loads, see [`super::Rod`]), so they never touch the
//! real elements. The maths of each loop is documented on [`super::Rod::step`].
//!
//! Each loop takes the layout as `NEXT`, the entries from one node (or element) to the next:
//! 1 for one rod, whose consecutive elements fill the lanes; `W` for a batch, where entry
//! `W i + l` is node i of throw l, so that every lane is a throw of its own and a loop's
//! neighbour is the next whole chunk. The formulas per entry are the same in both, so a throw
//! computes the same bits in either.

#![allow(clippy::too_many_arguments)]

use super::lanes::{below, chunks as lanes, chunks_mut as lanes_mut, Lanes, Real};
use super::rotation::{
    dot, exp_coefficients_series, relative_rotation_parts, relative_rotation_series,
    relative_rotation_vector, rotation_increment, turn, turned, EXP_SERIES_LIMIT, LOG_SERIES_LIMIT,
};

/// Three components, read-only.
pub struct Vec3s<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
}

/// Three components, written.
pub struct Vec3sMut<'a> {
    pub x: &'a mut [f64],
    pub y: &'a mut [f64],
    pub z: &'a mut [f64],
}

/// Nine director components (row-major), read-only.
pub type Frames<'a> = [&'a [f64]; 9];

/// x + h v, entry by entry.
pub fn drifted(x: &[f64], v: &[f64], h: f64) -> Vec<f64> {
    x.iter().zip(v).map(|(x, v)| h.mul_add(*v, *x)).collect()
}

/// The nine director columns from entry `offset` on, as `chunks` chunks. Written out (not
/// `map`ped) so that the compiler sees every length and drops the loops' bounds checks.
#[inline(always)]
fn lanes9<'a, const W: usize>(q: &Frames<'a>, offset: usize, chunks: usize) -> [&'a [[f64; W]]; 9] {
    [
        lanes::<W>(&q[0][offset..], chunks),
        lanes::<W>(&q[1][offset..], chunks),
        lanes::<W>(&q[2][offset..], chunks),
        lanes::<W>(&q[3][offset..], chunks),
        lanes::<W>(&q[4][offset..], chunks),
        lanes::<W>(&q[5][offset..], chunks),
        lanes::<W>(&q[6][offset..], chunks),
        lanes::<W>(&q[7][offset..], chunks),
        lanes::<W>(&q[8][offset..], chunks),
    ]
}

/// Chunk `i` of nine columns.
#[inline(always)]
fn load9<const W: usize, C: std::ops::Deref<Target = [[f64; W]]>>(
    columns: &[C; 9],
    i: usize,
) -> [Lanes<W>; 9] {
    [
        Lanes(columns[0][i]),
        Lanes(columns[1][i]),
        Lanes(columns[2][i]),
        Lanes(columns[3][i]),
        Lanes(columns[4][i]),
        Lanes(columns[5][i]),
        Lanes(columns[6][i]),
        Lanes(columns[7][i]),
        Lanes(columns[8][i]),
    ]
}

/// Constants of the element loop.
pub struct ElementConstants {
    pub element_length_m: f64,
    pub shear_stiffness: [f64; 3],
    pub inertia: [f64; 3],
}

/// Per element in `chunks` chunks: length, dilatation, the shear/stretch force f_e (lab
/// frame, written one node on so that node i finds f_i - f_(i-1) at its own entry and the
/// previous one) and the element-local torques (shear couple, Lagrangian transport, unsteady
/// dilatation, external).
/// Positions are those half a step ahead. Forces and torques of the padding (elements from
/// `elements` on) are set to zero.
#[inline(always)]
pub fn element_loads<const W: usize, const NEXT: usize>(
    c: &ElementConstants,
    chunks: usize,
    elements: usize,
    q: Frames<'_>,
    p: Vec3s<'_>,
    v: Vec3s<'_>,
    w: Vec3s<'_>,
    couple_d1: &[f64],
    couple_d2: &[f64],
    length: &mut [f64],
    dilatation: &mut [f64],
    f: Vec3sMut<'_>,
    t: Vec3sMut<'_>,
) {
    let k = Lanes::<W>::splat;
    let l_hat = c.element_length_m;
    let inv_l_hat = 1.0 / l_hat;
    let [s0, s1, s2] = c.shear_stiffness;
    // n = S sigma, sigma = Q t / l_hat - (0, 0, 1): S / l_hat folded.
    let (n_scale0, n_scale1, n_scale2) = (k(s0 * inv_l_hat), k(s1 * inv_l_hat), k(s2 * inv_l_hat));
    let (one, minus_s2) = (k(1.0), k(-s2));
    let (l_hat, inv_l_hat) = (k(l_hat), k(inv_l_hat));
    let (j0, j1, j2) = (k(c.inertia[0]), k(c.inertia[1]), k(c.inertia[2]));
    let q = lanes9::<W>(&q, 0, chunks);
    let (px, py, pz) = (
        lanes::<W>(p.x, chunks),
        lanes::<W>(p.y, chunks),
        lanes::<W>(p.z, chunks),
    );
    let (px1, py1, pz1) = (
        lanes::<W>(&p.x[NEXT..], chunks),
        lanes::<W>(&p.y[NEXT..], chunks),
        lanes::<W>(&p.z[NEXT..], chunks),
    );
    let (vx, vy, vz) = (
        lanes::<W>(v.x, chunks),
        lanes::<W>(v.y, chunks),
        lanes::<W>(v.z, chunks),
    );
    let (vx1, vy1, vz1) = (
        lanes::<W>(&v.x[NEXT..], chunks),
        lanes::<W>(&v.y[NEXT..], chunks),
        lanes::<W>(&v.z[NEXT..], chunks),
    );
    let (wx, wy, wz) = (
        lanes::<W>(w.x, chunks),
        lanes::<W>(w.y, chunks),
        lanes::<W>(w.z, chunks),
    );
    let (couple_d1, couple_d2) = (lanes::<W>(couple_d1, chunks), lanes::<W>(couple_d2, chunks));
    let (length, dilatation) = (
        lanes_mut::<W>(length, chunks),
        lanes_mut::<W>(dilatation, chunks),
    );
    let (fx, fy, fz) = (
        lanes_mut::<W>(&mut f.x[NEXT..], chunks),
        lanes_mut::<W>(&mut f.y[NEXT..], chunks),
        lanes_mut::<W>(&mut f.z[NEXT..], chunks),
    );
    let (tx, ty, tz) = (
        lanes_mut::<W>(t.x, chunks),
        lanes_mut::<W>(t.y, chunks),
        lanes_mut::<W>(t.z, chunks),
    );
    for e in 0..chunks {
        let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = load9(&q, e);
        let edge = [
            Lanes(px1[e]) - Lanes(px[e]),
            Lanes(py1[e]) - Lanes(py[e]),
            Lanes(pz1[e]) - Lanes(pz[e]),
        ];
        let l = dot(edge, edge).sqrt();
        // One division per element: 1 / e, l_hat / l and 1 / (l l_hat) all follow from 1 / l.
        let inv_l = one / l;
        let dil = l * inv_l_hat;
        let inv_dil = l_hat * inv_l;
        length[e] = l.0;
        dilatation[e] = dil.0;
        // The edge in the element frame, Q t.
        let (a0, a1, a2) = (
            dot([q0, q1, q2], edge),
            dot([q3, q4, q5], edge),
            dot([q6, q7, q8], edge),
        );
        let (n0, n1, n2) = (a0 * n_scale0, a1 * n_scale1, a2.mul_add(n_scale2, minus_s2));
        let stress = [n0, n1, n2];
        fx[e] = (dot([q0, q3, q6], stress) * inv_dil).0;
        fy[e] = (dot([q1, q4, q7], stress) * inv_dil).0;
        fz[e] = (dot([q2, q5, q8], stress) * inv_dil).0;
        // (Q t / l x n) l_hat
        let (u0, u1, u2) = (a0 * inv_dil, a1 * inv_dil, a2 * inv_dil);
        let t0 = u1.mul_add(n2, -(u2 * n1));
        let t1 = u2.mul_add(n0, -(u0 * n2));
        let t2 = u0.mul_add(n1, -(u1 * n0));
        // (J w / e) x w + (J w / e^2) de/dt, de/dt = t . (v_(e+1) - v_e) / (l l_hat).
        let (w0, w1, w2) = (Lanes(wx[e]), Lanes(wy[e]), Lanes(wz[e]));
        let (k0, k1, k2) = (j0 * w0 * inv_dil, j1 * w1 * inv_dil, j2 * w2 * inv_dil);
        let t0 = (-k2).mul_add(w1, k1.mul_add(w2, t0));
        let t1 = (-k0).mul_add(w2, k2.mul_add(w0, t1));
        let t2 = (-k1).mul_add(w0, k0.mul_add(w1, t2));
        let edge_rate = [
            Lanes(vx1[e]) - Lanes(vx[e]),
            Lanes(vy1[e]) - Lanes(vy[e]),
            Lanes(vz1[e]) - Lanes(vz[e]),
        ];
        let rate = dot(edge, edge_rate) * (inv_l * inv_l_hat) * inv_dil;
        tx[e] = (k0.mul_add(rate, t0) + Lanes(couple_d1[e])).0;
        ty[e] = (k1.mul_add(rate, t1) + Lanes(couple_d2[e])).0;
        tz[e] = k2.mul_add(rate, t2).0;
    }
    for component in [f.x, f.y, f.z] {
        component[(elements + 1) * NEXT..].fill(0.0);
    }
    for component in [t.x, t.y, t.z] {
        component[elements * NEXT..].fill(0.0);
    }
}

/// The bending terms of one Voronoi region from its rotation vector phi and 1 / eps^3:
/// tau = B kappa (kappa = phi / D_hat), d = tau / eps^3 and a = (kappa x tau) D_hat / eps^3 / 2.
/// B is diagonal, so kappa x tau = (k1 k2 (B2 - B1), k2 k0 (B0 - B2), k0 k1 (B1 - B0)): with
/// the constants folded, d = phi (B / D_hat) / eps^3 and a_0 = phi1 phi2 (B2 - B1) / (2 D_hat)
/// / eps^3 and so on.
#[inline(always)]
fn bending_at<T: Real>(c: &BendConstants, phi: [T; 3], inv_eps3: T) -> ([T; 3], [T; 3]) {
    let k = T::splat;
    let [p0, p1, p2] = phi;
    let (g0, g1, g2) = (
        k(c.cross[0]) * inv_eps3,
        k(c.cross[1]) * inv_eps3,
        k(c.cross[2]) * inv_eps3,
    );
    (
        [
            p0 * k(c.direct[0]) * inv_eps3,
            p1 * k(c.direct[1]) * inv_eps3,
            p2 * k(c.direct[2]) * inv_eps3,
        ],
        [p1 * p2 * g0, p2 * p0 * g1, p0 * p1 * g2],
    )
}

/// The constants of [`bending_at`].
struct BendConstants {
    /// B / D_hat.
    direct: [f64; 3],
    /// (B2 - B1, B0 - B2, B1 - B0) / (2 D_hat).
    cross: [f64; 3],
}

impl BendConstants {
    fn new(element_length_m: f64, [b0, b1, b2]: [f64; 3]) -> BendConstants {
        let l_hat = element_length_m;
        BendConstants {
            direct: [b0 / l_hat, b1 / l_hat, b2 / l_hat],
            cross: [
                (b2 - b1) / (2.0 * l_hat),
                (b0 - b2) / (2.0 * l_hat),
                (b1 - b0) / (2.0 * l_hat),
            ],
        }
    }
}

/// The lanes of a step whose regions are redone exactly, given which accumulator lanes
/// `flagged` a region too large for the series. One rod (`NEXT` = 1, its elements across the
/// lanes): the whole rod, as lane 0, if any lane is flagged. A batch (`NEXT` = `W`, one
/// throw per lane): each flagged throw on its own, so a throw is redone exactly when it would
/// be on its own.
#[inline(always)]
fn redo_lanes<const W: usize, const NEXT: usize>(
    flagged: impl Fn(usize) -> bool,
) -> impl Iterator<Item = usize> {
    let one_rod = NEXT == 1 && (0..W).any(&flagged);
    (0..W).filter(move |&l| {
        if NEXT == 1 {
            l == 0 && one_rod
        } else {
            flagged(l)
        }
    })
}

/// Per Voronoi region j in `chunks` chunks (between elements j and j + 1): the rotation
/// vector phi_j with Q_(j+1) = exp(-[phi]x) Q_j, and from it the bending terms d and a (see
/// [`bending_at`]), written one node on (at entry j + 1 of one rod) so that element e finds
/// its two regions at its own entry and the next. Branch-free by the series; if any of the
/// `regions` real ones of a rod (those where `real_region` is nonzero) has too large an angle,
/// all of that rod's are redone exactly (see [`redo_lanes`]). Regions from `regions` on are
/// set to zero.
#[inline(always)]
pub fn bending_terms<const W: usize, const NEXT: usize>(
    element_length_m: f64,
    bend_stiffness: [f64; 3],
    chunks: usize,
    regions: usize,
    real_region: &[f64],
    q: Frames<'_>,
    length: &[f64],
    d: Vec3sMut<'_>,
    a: Vec3sMut<'_>,
) {
    let constants = BendConstants::new(element_length_m, bend_stiffness);
    let half_over_l_hat = 0.5 / element_length_m;
    let prev_frames = lanes9::<W>(&q, 0, chunks);
    let next_frames = lanes9::<W>(&q, NEXT, chunks);
    let (length_prev, length_next) = (
        lanes::<W>(length, chunks),
        lanes::<W>(&length[NEXT..], chunks),
    );
    let real_region = lanes::<W>(real_region, chunks);
    let (dx, dy, dz) = (
        lanes_mut::<W>(&mut d.x[NEXT..], chunks),
        lanes_mut::<W>(&mut d.y[NEXT..], chunks),
        lanes_mut::<W>(&mut d.z[NEXT..], chunks),
    );
    let (ax, ay, az) = (
        lanes_mut::<W>(&mut a.x[NEXT..], chunks),
        lanes_mut::<W>(&mut a.y[NEXT..], chunks),
        lanes_mut::<W>(&mut a.z[NEXT..], chunks),
    );
    let one = Lanes::<W>::splat(1.0);
    let half_over_l_hat_lanes = Lanes::<W>::splat(half_over_l_hat);
    let zero = Lanes::<W>::splat(0.0);
    // Over the real regions: the largest u and the smallest 1 + cos, tested after the loop.
    let (mut largest_u, mut smallest_one_plus_cos) = (zero, one);
    for j in 0..chunks {
        let prev = load9(&prev_frames, j);
        let next = load9(&next_frames, j);
        let (s, one_plus_cos) = relative_rotation_parts(&prev, &next);
        // The Voronoi dilatation; one division gives both 1 / (1 + cos) and 1 / eps^3.
        let eps = (Lanes(length_prev[j]) + Lanes(length_next[j])) * half_over_l_hat_lanes;
        let eps3 = eps * eps * eps;
        let inv_both = one / (one_plus_cos * eps3);
        let (phi, u) = relative_rotation_series(s, inv_both * eps3);
        let real = Lanes(real_region[j]);
        largest_u = largest_u.max(real.select_below(0.5, zero, u));
        smallest_one_plus_cos =
            smallest_one_plus_cos.min(real.select_below(0.5, one, one_plus_cos));
        let (dj, aj) = bending_at(&constants, phi, inv_both * one_plus_cos);
        (dx[j], dy[j], dz[j]) = (dj[0].0, dj[1].0, dj[2].0);
        (ax[j], ay[j], az[j]) = (aj[0].0, aj[1].0, aj[2].0);
    }
    let (dx, dy, dz) = (&mut d.x[NEXT..], &mut d.y[NEXT..], &mut d.z[NEXT..]);
    let (ax, ay, az) = (&mut a.x[NEXT..], &mut a.y[NEXT..], &mut a.z[NEXT..]);
    let flagged = |l: usize| {
        !below(largest_u.0[l], LOG_SERIES_LIMIT) || !below(0.5, smallest_one_plus_cos.0[l])
    };
    for lane in redo_lanes::<W, NEXT>(flagged) {
        for j in 0..regions {
            let (this, next) = (j * NEXT + lane, (j + 1) * NEXT + lane);
            let prev: [f64; 9] = std::array::from_fn(|k| q[k][this]);
            let next_frame: [f64; 9] = std::array::from_fn(|k| q[k][next]);
            let phi = relative_rotation_vector(&prev, &next_frame);
            let eps = (length[this] + length[next]) * half_over_l_hat;
            let (dj, aj) = bending_at(&constants, phi, 1.0 / (eps * eps * eps));
            [dx[this], dy[this], dz[this]] = dj;
            [ax[this], ay[this], az[this]] = aj;
        }
    }
    for component in [dx, dy, dz, ax, ay, az] {
        component[regions * NEXT..].fill(0.0);
    }
}

/// w += dt e J^-1 T with T the element torque plus the bending terms spread onto the element,
/// (d_e - d_(e-1)) + (a_e + a_(e-1)) (zero beyond the ends), then damped; element 0 is
/// clamped at rest. Returns a sum that is finite in a lane while all of that lane's are: for a
/// batch, per throw.
#[inline(always)]
pub fn kick_elements<const W: usize, const NEXT: usize>(
    step_over_inertia: [f64; 3],
    damping: f64,
    chunks: usize,
    dilatation: &[f64],
    t: Vec3s<'_>,
    d: Vec3s<'_>,
    a: Vec3s<'_>,
    w: Vec3sMut<'_>,
) -> Lanes<W> {
    let dilatation = lanes::<W>(dilatation, chunks);
    let (tx, ty, tz) = (
        lanes::<W>(t.x, chunks),
        lanes::<W>(t.y, chunks),
        lanes::<W>(t.z, chunks),
    );
    let (dx, dy, dz) = (
        lanes::<W>(d.x, chunks),
        lanes::<W>(d.y, chunks),
        lanes::<W>(d.z, chunks),
    );
    let (dx1, dy1, dz1) = (
        lanes::<W>(&d.x[NEXT..], chunks),
        lanes::<W>(&d.y[NEXT..], chunks),
        lanes::<W>(&d.z[NEXT..], chunks),
    );
    let (ax, ay, az) = (
        lanes::<W>(a.x, chunks),
        lanes::<W>(a.y, chunks),
        lanes::<W>(a.z, chunks),
    );
    let (ax1, ay1, az1) = (
        lanes::<W>(&a.x[NEXT..], chunks),
        lanes::<W>(&a.y[NEXT..], chunks),
        lanes::<W>(&a.z[NEXT..], chunks),
    );
    let (wx, wy, wz) = (
        lanes_mut::<W>(w.x, chunks),
        lanes_mut::<W>(w.y, chunks),
        lanes_mut::<W>(w.z, chunks),
    );
    let (i0, i1, i2) = (
        Lanes::<W>::splat(step_over_inertia[0]),
        Lanes::<W>::splat(step_over_inertia[1]),
        Lanes::<W>::splat(step_over_inertia[2]),
    );
    let damping = Lanes::<W>::splat(damping);
    // Stays zero while everything is finite (an inf or NaN times zero is NaN): a vector sum
    // instead of a per-lane test in the loop.
    let (zero, mut poison) = (Lanes::<W>::splat(0.0), Lanes::<W>::splat(0.0));
    for e in 0..chunks {
        let dil = Lanes(dilatation[e]);
        let t0 = Lanes(tx[e]) + ((Lanes(dx1[e]) - Lanes(dx[e])) + (Lanes(ax1[e]) + Lanes(ax[e])));
        let t1 = Lanes(ty[e]) + ((Lanes(dy1[e]) - Lanes(dy[e])) + (Lanes(ay1[e]) + Lanes(ay[e])));
        let t2 = Lanes(tz[e]) + ((Lanes(dz1[e]) - Lanes(dz[e])) + (Lanes(az1[e]) + Lanes(az[e])));
        let w0 = (i0 * dil).mul_add(t0, Lanes(wx[e])) * damping;
        let w1 = (i1 * dil).mul_add(t1, Lanes(wy[e])) * damping;
        let w2 = (i2 * dil).mul_add(t2, Lanes(wz[e])) * damping;
        poison = (w0 + w1 + w2).mul_add(zero, poison);
        (wx[e], wy[e], wz[e]) = (w0.0, w1.0, w2.0);
    }
    w.x[..NEXT].fill(0.0);
    w.y[..NEXT].fill(0.0);
    w.z[..NEXT].fill(0.0);
    poison
}

/// Per node in `chunks` chunks: v += dt (F + gravity) / m with F_i = f_i - f_(i-1) (f stored
/// one index up), then damped; then the positions drift a half step to the full step and on
/// by another half step, ahead for the next step's loads. Node 0 (clamped) and the padding
/// have zero `step_over_mass` and `gravity_step`, so they stay at rest. Returns a sum finite
/// in a lane while all of that lane's velocities are (as [`kick_elements`]).
#[inline(always)]
pub fn kick_and_drift_nodes<const W: usize, const NEXT: usize>(
    step_over_mass: &[f64],
    gravity_step: &[f64],
    damping: f64,
    half_dt: f64,
    chunks: usize,
    f: Vec3s<'_>,
    v: Vec3sMut<'_>,
    position: Vec3sMut<'_>,
    position_ahead: Vec3sMut<'_>,
) -> Lanes<W> {
    let (fx, fy, fz) = (
        lanes::<W>(f.x, chunks),
        lanes::<W>(f.y, chunks),
        lanes::<W>(f.z, chunks),
    );
    let (fx1, fy1, fz1) = (
        lanes::<W>(&f.x[NEXT..], chunks),
        lanes::<W>(&f.y[NEXT..], chunks),
        lanes::<W>(&f.z[NEXT..], chunks),
    );
    let (step, gravity_step) = (
        lanes::<W>(step_over_mass, chunks),
        lanes::<W>(gravity_step, chunks),
    );
    let (vx, vy, vz) = (
        lanes_mut::<W>(v.x, chunks),
        lanes_mut::<W>(v.y, chunks),
        lanes_mut::<W>(v.z, chunks),
    );
    let (x, y, z) = (
        lanes_mut::<W>(position.x, chunks),
        lanes_mut::<W>(position.y, chunks),
        lanes_mut::<W>(position.z, chunks),
    );
    let (xa, ya, za) = (
        lanes_mut::<W>(position_ahead.x, chunks),
        lanes_mut::<W>(position_ahead.y, chunks),
        lanes_mut::<W>(position_ahead.z, chunks),
    );
    let (damping, h) = (Lanes::<W>::splat(damping), Lanes::<W>::splat(half_dt));
    // As in kick_elements: zero while all is finite.
    let (zero, mut poison) = (Lanes::<W>::splat(0.0), Lanes::<W>::splat(0.0));
    for i in 0..chunks {
        let s = Lanes(step[i]);
        let v0 = s.mul_add(Lanes(fx1[i]) - Lanes(fx[i]), Lanes(vx[i])) * damping;
        let v1 = s.mul_add(Lanes(fy1[i]) - Lanes(fy[i]), Lanes(vy[i])) * damping;
        let v2 = (s.mul_add(Lanes(fz1[i]) - Lanes(fz[i]), Lanes(vz[i])) - Lanes(gravity_step[i]))
            * damping;
        poison = (v0 + v1 + v2).mul_add(zero, poison);
        let (x0, x1, x2) = (
            h.mul_add(v0, Lanes(xa[i])),
            h.mul_add(v1, Lanes(ya[i])),
            h.mul_add(v2, Lanes(za[i])),
        );
        (vx[i], vy[i], vz[i]) = (v0.0, v1.0, v2.0);
        (x[i], y[i], z[i]) = (x0.0, x1.0, x2.0);
        (xa[i], ya[i], za[i]) = (
            h.mul_add(v0, x0).0,
            h.mul_add(v1, x1).0,
            h.mul_add(v2, x2).0,
        );
    }
    poison
}

/// Q_e = exp(-[w_e h]x) Q_e for the elements in `chunks` chunks (a zero w, as for the
/// clamped element 0 and the padding, turns by exactly the identity). Branch-free by the
/// series; a turn too large for it (|w| h >= 0.0316, see [`EXP_SERIES_LIMIT`]) is redone
/// exactly.
#[inline(always)]
pub fn turn_directors<const W: usize>(h: f64, chunks: usize, w: Vec3s<'_>, q: [&mut [f64]; 9]) {
    let (wx, wy, wz) = (
        lanes::<W>(w.x, chunks),
        lanes::<W>(w.y, chunks),
        lanes::<W>(w.z, chunks),
    );
    // Nine separate locals (not an array indexed in a loop), so the compiler keeps their
    // lengths and drops the bounds checks.
    let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = q;
    let (q0, q1, q2) = (
        lanes_mut::<W>(q0, chunks),
        lanes_mut::<W>(q1, chunks),
        lanes_mut::<W>(q2, chunks),
    );
    let (q3, q4, q5) = (
        lanes_mut::<W>(q3, chunks),
        lanes_mut::<W>(q4, chunks),
        lanes_mut::<W>(q5, chunks),
    );
    let (q6, q7, q8) = (
        lanes_mut::<W>(q6, chunks),
        lanes_mut::<W>(q7, chunks),
        lanes_mut::<W>(q8, chunks),
    );
    let step = Lanes::<W>::splat(h);
    // The largest turn, tested after the loop. (A NaN w has already failed the kick's
    // finiteness check, so the step fails whatever its frames become.)
    let mut largest = Lanes::<W>::splat(0.0);
    for e in 0..chunks {
        let phi = [
            step * Lanes(wx[e]),
            step * Lanes(wy[e]),
            step * Lanes(wz[e]),
        ];
        let theta2 = dot(phi, phi);
        largest = largest.max(theta2);
        let (a, b) = exp_coefficients_series(theta2);
        let increment = rotation_increment(phi, theta2, a, b);
        let old = [
            Lanes(q0[e]),
            Lanes(q1[e]),
            Lanes(q2[e]),
            Lanes(q3[e]),
            Lanes(q4[e]),
            Lanes(q5[e]),
            Lanes(q6[e]),
            Lanes(q7[e]),
            Lanes(q8[e]),
        ];
        // A large turn keeps the old frame here and is redone below.
        let new = turned(&increment, &old);
        let pick = |k: usize| theta2.select_below(EXP_SERIES_LIMIT, new[k], old[k]).0;
        (q0[e], q1[e], q2[e]) = (pick(0), pick(1), pick(2));
        (q3[e], q4[e], q5[e]) = (pick(3), pick(4), pick(5));
        (q6[e], q7[e], q8[e]) = (pick(6), pick(7), pick(8));
    }
    if largest.any_not_below(EXP_SERIES_LIMIT) {
        let mut columns = [q0, q1, q2, q3, q4, q5, q6, q7, q8];
        for e in 0..chunks * W {
            let (c, lane) = (e / W, e % W);
            let phi = [h * wx[c][lane], h * wy[c][lane], h * wz[c][lane]];
            if !below(dot(phi, phi), EXP_SERIES_LIMIT) {
                let old: [f64; 9] = std::array::from_fn(|k| columns[k][c][lane]);
                let new = turn(phi, &old);
                for (column, value) in columns.iter_mut().zip(new) {
                    column[c][lane] = value;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rod::lanes::LANES;
    use crate::rod::rotation::exp_rotation;

    const L_HAT: f64 = 0.02;
    const B: [f64; 3] = [0.3, 0.3, 0.2];

    /// Nine columns (width + 1 entries each) from frames given per element.
    fn columns(frames: &[[f64; 9]]) -> Vec<Vec<f64>> {
        (0..9)
            .map(|k| frames.iter().map(|f| f[k]).collect())
            .collect()
    }

    /// The bending terms of `regions` real regions between `frames` by the kernel, and by the
    /// scalar exact inverse, region by region.
    fn kernel_and_scalar(frames: &[[f64; 9]], regions: usize) -> [(Vec<f64>, Vec<f64>); 6] {
        let len = frames.len();
        let chunks = (len - 1) / LANES;
        let q = columns(frames);
        let q: Frames<'_> = std::array::from_fn(|k| q[k].as_slice());
        let length: Vec<f64> = (0..len).map(|e| L_HAT * (1.0 + 0.01 * e as f64)).collect();
        let real: Vec<f64> = (0..len).map(|j| f64::from(j < regions)).collect();
        let mut out: [Vec<f64>; 6] = std::array::from_fn(|_| vec![f64::NAN; len]);
        let [dx, dy, dz, ax, ay, az] = &mut out;
        let (d, a) = (
            Vec3sMut {
                x: dx,
                y: dy,
                z: dz,
            },
            Vec3sMut {
                x: ax,
                y: ay,
                z: az,
            },
        );
        bending_terms::<LANES, 1>(L_HAT, B, chunks, regions, &real, q, &length, d, a);
        for (c, component) in out.iter().enumerate() {
            assert!(
                component[regions + 1..].iter().all(|&x| x == 0.0),
                "component {c}: the padding regions are zeroed"
            );
        }
        let constants = BendConstants::new(L_HAT, B);
        std::array::from_fn(|c| {
            let expected = (0..regions)
                .map(|j| {
                    let phi = relative_rotation_vector(&frames[j], &frames[j + 1]);
                    let eps = (length[j] + length[j + 1]) * (0.5 / L_HAT);
                    let (d, a) = bending_at(&constants, phi, 1.0 / (eps * eps * eps));
                    if c < 3 {
                        d[c]
                    } else {
                        a[c - 3]
                    }
                })
                .collect();
            (out[c][1..=regions].to_vec(), expected)
        })
    }

    /// Frames turning by `turn(j)` from element j to j + 1.
    fn frames(len: usize, turn: impl Fn(usize) -> [f64; 3]) -> Vec<[f64; 9]> {
        let mut frame = exp_rotation([0.3, -0.2, 0.9]);
        (0..len)
            .map(|j| {
                let this = frame;
                frame = super::turn(turn(j), &frame);
                this
            })
            .collect()
    }

    #[test]
    fn bending_series_matches_the_exact_inverse_at_small_angles() {
        // 9 elements (two chunks of regions), 7 real regions at up to 0.1 rad. The series is
        // exact to f64; the two paths differ by the rounding of a few operations (1e-14).
        let frames = frames(9, |j| [0.01 * j as f64, -0.004 * j as f64, 0.002]);
        for (component, (ours, exact)) in kernel_and_scalar(&frames, 7).iter().enumerate() {
            for (j, (x, y)) in ours.iter().zip(exact).enumerate() {
                let scale = exact.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(
                    (x - y).abs() <= 1e-14 * scale,
                    "component {component}, region {j}: {x} vs {y}"
                );
            }
        }
    }

    #[test]
    fn a_large_real_angle_redoes_the_bending_exactly() {
        // Region 2 turns by 0.8 rad (u = tan^2(0.4) = 0.18, beyond the series).
        let frames = frames(9, |j| {
            if j == 2 {
                [0.0, 0.8, 0.0]
            } else {
                [0.01, 0.0, 0.0]
            }
        });
        for (component, (ours, exact)) in kernel_and_scalar(&frames, 5).iter().enumerate() {
            assert_eq!(ours, exact, "component {component}");
        }
    }

    #[test]
    fn a_large_angle_in_the_padding_leaves_the_real_regions_alone() {
        // Regions from 3 on are padding; the one from element 3 to 4 is a half turn.
        let frames = frames(9, |j| {
            if j == 3 {
                [0.0, 3.0, 0.0]
            } else {
                [0.01, 0.0, 0.0]
            }
        });
        let result = kernel_and_scalar(&frames, 3);
        for (component, (ours, exact)) in result.iter().enumerate() {
            for (x, y) in ours.iter().zip(exact) {
                assert!(
                    (x - y).abs() <= 1e-14 * y.abs().max(1e-300),
                    "component {component}"
                );
            }
        }
    }

    #[test]
    fn a_large_turn_is_redone_exactly_and_small_ones_match_the_scalar_turn() {
        let h = 1e-3;
        let old: Vec<[f64; 9]> = (0..5)
            .map(|e| exp_rotation([0.1 * e as f64, 0.2, -0.3]))
            .collect();
        // Lane 2 turns by |w| h = 0.5 rad, far beyond the series.
        let w: [[f64; 3]; 4] = [
            [0.0; 3],
            [3.0, -1.0, 2.0],
            [300.0, 400.0, 0.0],
            [-5.0, 0.5, 1.0],
        ];
        let (wx, wy, wz): (Vec<f64>, Vec<f64>, Vec<f64>) = (
            w.iter().map(|w| w[0]).collect(),
            w.iter().map(|w| w[1]).collect(),
            w.iter().map(|w| w[2]).collect(),
        );
        let mut q = columns(&old);
        let [q0, q1, q2, q3, q4, q5, q6, q7, q8] = &mut q[..] else {
            unreachable!("nine columns")
        };
        let w = Vec3s {
            x: &wx,
            y: &wy,
            z: &wz,
        };
        turn_directors::<LANES>(h, 1, w, [q0, q1, q2, q3, q4, q5, q6, q7, q8]);
        for e in 0..4 {
            let phi = [h * wx[e], h * wy[e], h * wz[e]];
            let expected = super::turn(phi, &old[e]);
            let ours: [f64; 9] = std::array::from_fn(|k| q[k][e]);
            assert_eq!(ours, expected, "element {e}");
        }
        assert_eq!(q[0][4], old[4][0], "the spare entry is not touched");
    }
}
