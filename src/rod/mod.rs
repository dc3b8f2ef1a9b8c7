//! The discrete Cosserat rod (Gazzola et al. 2018) and its position-Verlet stepper.
//!
//! n elements between n+1 nodes. Nodes carry positions x_i, velocities v_i and lumped masses
//! m_i; elements carry director frames Q_e (rows d1, d2, d3 in the lab frame) and angular
//! velocities w_e in their own frame. Per step of dt (PyElastica's `PositionVerlet`):
//!
//! 1. half-step drift: x += dt/2 v, Q = exp(-[w dt/2]x) Q;
//! 2. internal forces and torques at t + dt/2 (see [`Rod::step`]) plus gravity and the
//!    external element couples;
//! 3. kick: v += dt F/m, w += dt e J^-1 T; clamp node 0 and element 0; damp both by exp(-gamma dt);
//! 4. half-step drift again.
//!
//! The two director half-drifts of consecutive steps use the same w and compose exactly
//! into one full-step rotation, so the rod keeps its directors half a step ahead
//! and turns them once per step; [`Rod::directors`] gives the frames at the full step.
//! State is stored component by component (structure of arrays) so the per-element loops
//! vectorise; nothing allocates while stepping.

pub mod rotation;

use crate::scenario::Scenario;
use crate::{Error, Result};
use rotation::{exp_rotation, mat_mul, relative_rotation_vector};

/// Shear correction for a circular section at Poisson ratio 0.5 (Kaneko 1975).
pub const SHEAR_CORRECTION: f64 = 27.0 / 28.0;

/// The constants of a uniform rod, derived from a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct RodModel {
    /// Number of elements n.
    pub elements: usize,
    /// Rest length of every element, l_hat (also the interior Voronoi rest length).
    pub element_length_m: f64,
    /// Lumped node masses (n + 1).
    pub node_mass_kg: Vec<f64>,
    /// Diagonal of an element's mass second moment J = rho l_hat diag(I, I, 2I).
    pub inertia: [f64; 3],
    /// Diagonal of the shear/stretch matrix S = diag(alpha_c G A, alpha_c G A, E A).
    pub shear_stiffness: [f64; 3],
    /// Diagonal of the bend/twist matrix B = diag(E I, E I, 2 G I).
    pub bend_stiffness: [f64; 3],
    /// Gravity along -z.
    pub gravity_m_s2: f64,
    /// Rate gamma of the uniform damper.
    pub damping_per_s: f64,
    /// The time step.
    pub time_step_s: f64,
}

impl RodModel {
    /// The rod of a scenario.
    pub fn new(scenario: &Scenario) -> RodModel {
        let p = &scenario.rod;
        let n = p.elements;
        let l_hat = scenario.element_length_m();
        let area = std::f64::consts::PI * p.radius_m * p.radius_m;
        let second_moment = area * p.radius_m * p.radius_m / 4.0;
        let element_mass = p.density_kg_m3 * area * l_hat;
        let mut node_mass_kg = vec![element_mass; n + 1];
        node_mass_kg[0] = 0.5 * element_mass;
        node_mass_kg[n] = 0.5 * element_mass;
        let j = p.density_kg_m3 * l_hat * second_moment;
        RodModel {
            elements: n,
            element_length_m: l_hat,
            node_mass_kg,
            inertia: [j, j, 2.0 * j],
            shear_stiffness: [
                SHEAR_CORRECTION * p.shear_modulus_pa * area,
                SHEAR_CORRECTION * p.shear_modulus_pa * area,
                p.youngs_modulus_pa * area,
            ],
            bend_stiffness: [
                p.youngs_modulus_pa * second_moment,
                p.youngs_modulus_pa * second_moment,
                2.0 * p.shear_modulus_pa * second_moment,
            ],
            gravity_m_s2: scenario.gravity_m_s2,
            damping_per_s: p.damping_per_s,
            time_step_s: scenario.time_step_s,
        }
    }
}

/// The rest director frame: d1 = x, d2 = -y, d3 = -z (rows).
pub const REST_DIRECTORS: [f64; 9] = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];

/// Three components stored as three arrays.
type Soa3 = [Vec<f64>; 3];

/// A rod's state and the scratch space of one step.
#[derive(Debug, Clone)]
pub struct Rod {
    model: RodModel,
    steps_done: usize,
    position: Soa3,
    velocity: Soa3,
    /// Directors half a step ahead of the positions (see the module docs), row-major.
    directors: [Vec<f64>; 9],
    omega: Soa3,
    // Scratch, per element.
    length: Vec<f64>,
    dilatation: Vec<f64>,
    force: Soa3,
    torque: Soa3,
    // Scratch, per Voronoi region: Delta and Average terms of the bending torque.
    bend_difference: Soa3,
    bend_average: Soa3,
}

impl Rod {
    /// A straight rod at rest, hanging from the origin along -z.
    pub fn new(model: RodModel) -> Rod {
        let n = model.elements;
        let l_hat = model.element_length_m;
        let soa = |len: usize| [vec![0.0; len], vec![0.0; len], vec![0.0; len]];
        let mut position = soa(n + 1);
        for (i, z) in position[2].iter_mut().enumerate() {
            *z = -(i as f64) * l_hat;
        }
        let directors = std::array::from_fn(|k| vec![REST_DIRECTORS[k]; n]);
        Rod {
            model,
            steps_done: 0,
            position,
            velocity: soa(n + 1),
            directors,
            omega: soa(n),
            length: vec![l_hat; n],
            dilatation: vec![1.0; n],
            force: soa(n),
            torque: soa(n),
            bend_difference: soa(n - 1),
            bend_average: soa(n - 1),
        }
    }

    /// The rod's constants.
    pub fn model(&self) -> &RodModel {
        &self.model
    }

    /// Steps taken since construction.
    pub fn steps_done(&self) -> usize {
        self.steps_done
    }

    /// Simulated time since construction.
    pub fn time_s(&self) -> f64 {
        self.steps_done as f64 * self.model.time_step_s
    }

    /// Position of node `i`.
    pub fn node_position(&self, i: usize) -> [f64; 3] {
        [
            self.position[0][i],
            self.position[1][i],
            self.position[2][i],
        ]
    }

    /// Velocity of node `i`.
    pub fn node_velocity(&self, i: usize) -> [f64; 3] {
        [
            self.velocity[0][i],
            self.velocity[1][i],
            self.velocity[2][i],
        ]
    }

    /// Position of the tip (node n).
    pub fn tip_position(&self) -> [f64; 3] {
        self.node_position(self.model.elements)
    }

    /// Velocity of the tip.
    pub fn tip_velocity(&self) -> [f64; 3] {
        self.node_velocity(self.model.elements)
    }

    /// All node positions, base to tip.
    pub fn positions(&self) -> Vec<[f64; 3]> {
        (0..=self.model.elements)
            .map(|i| self.node_position(i))
            .collect()
    }

    /// Writes all node positions into `out` (reusing its allocation).
    pub fn positions_into(&self, out: &mut Vec<[f64; 3]>) {
        out.clear();
        out.extend((0..=self.model.elements).map(|i| self.node_position(i)));
    }

    /// Angular velocity of element `e`, in its own frame.
    pub fn angular_velocity(&self, e: usize) -> [f64; 3] {
        [self.omega[0][e], self.omega[1][e], self.omega[2][e]]
    }

    fn leading_directors(&self, e: usize) -> [f64; 9] {
        std::array::from_fn(|k| self.directors[k][e])
    }

    /// The director frame of element `e` at the current step (rows d1, d2, d3).
    pub fn directors(&self, e: usize) -> [f64; 9] {
        let w = self.angular_velocity(e);
        let h = -0.5 * self.model.time_step_s;
        mat_mul(
            &exp_rotation([h * w[0], h * w[1], h * w[2]]),
            &self.leading_directors(e),
        )
    }

    /// Sets the velocity of node `i` (for initial conditions; node 0 stays clamped).
    pub fn set_node_velocity(&mut self, i: usize, v: [f64; 3]) {
        if i == 0 {
            return;
        }
        for k in 0..3 {
            self.velocity[k][i] = v[k];
        }
    }

    /// Sets the angular velocity of element `e`, in its frame (element 0 stays clamped).
    pub fn set_angular_velocity(&mut self, e: usize, w: [f64; 3]) {
        if e == 0 {
            return;
        }
        let current = self.directors(e);
        let h = 0.5 * self.model.time_step_s;
        let lead = mat_mul(&exp_rotation([h * w[0], h * w[1], h * w[2]]), &current);
        for k in 0..3 {
            self.omega[k][e] = w[k];
        }
        for (k, value) in lead.into_iter().enumerate() {
            self.directors[k][e] = value;
        }
    }

    /// The curvature-twist vector kappa of Voronoi region j (between elements j and j+1),
    /// in 1/m, at the current step.
    pub fn curvature(&self, j: usize) -> [f64; 3] {
        let phi = relative_rotation_vector(&self.directors(j), &self.directors(j + 1));
        phi.map(|p| p / self.model.element_length_m)
    }

    /// Mechanical energy in J: translational and rotational kinetic, bending/twist and
    /// shear/stretch strain energy, and gravitational potential (zero at z = 0).
    pub fn energy(&self) -> RodEnergy {
        let m = &self.model;
        let n = m.elements;
        let l_hat = m.element_length_m;
        let mut energy = RodEnergy::default();
        for i in 0..=n {
            let v = self.node_velocity(i);
            energy.translational += 0.5 * m.node_mass_kg[i] * dot(v, v);
            energy.gravitational += m.node_mass_kg[i] * m.gravity_m_s2 * self.position[2][i];
        }
        let frames: Vec<[f64; 9]> = (0..n).map(|e| self.directors(e)).collect();
        for (e, q) in frames.iter().enumerate() {
            let w = self.angular_velocity(e);
            let t = sub(self.node_position(e + 1), self.node_position(e));
            let dilatation = dot(t, t).sqrt() / l_hat;
            let jw = [0, 1, 2].map(|k| m.inertia[k] * w[k]);
            energy.rotational += 0.5 * dot(w, jw) / dilatation;
            let qt = mat_vec(q, t);
            let sigma = [qt[0] / l_hat, qt[1] / l_hat, qt[2] / l_hat - 1.0];
            let s_sigma = [0, 1, 2].map(|k| m.shear_stiffness[k] * sigma[k]);
            energy.shear_stretch += 0.5 * dot(sigma, s_sigma) * l_hat;
        }
        for j in 0..n - 1 {
            let kappa = relative_rotation_vector(&frames[j], &frames[j + 1]).map(|p| p / l_hat);
            let b_kappa = [0, 1, 2].map(|k| m.bend_stiffness[k] * kappa[k]);
            energy.bend_twist += 0.5 * dot(kappa, b_kappa) * l_hat;
        }
        energy
    }

    /// One time step, with the external couples on each element (N*m, about d1 and d2 of
    /// the element) held at their values for t + dt/2. Fails if the state stops being finite.
    ///
    /// Internal loads at t + dt/2, with e_e = l_e / l_hat the dilatation and eps_j the
    /// Voronoi dilatation:
    /// - shear/stretch strain sigma_e = Q_e t_e / l_hat - d3 and stress n_e = S sigma_e;
    ///   nodal force F_i = f_i - f_(i-1), f_e = Q_e^T n_e / e_e;
    /// - kappa_j = log(Q_(j+1) Q_j^T) / D_hat and couple tau_j = B kappa_j;
    /// - element torque Delta(tau / eps^3) + Average((kappa x tau) D_hat / eps^3)
    ///   + (Q_e t_e / l_e x n_e) l_hat + (J w / e) x w + (J w / e^2) de/dt.
    pub fn step(&mut self, couple_d1: &[f64], couple_d2: &[f64]) -> Result<()> {
        let n = self.model.elements;
        assert!(
            couple_d1.len() == n && couple_d2.len() == n,
            "one couple per element"
        );
        #[cfg(target_arch = "x86_64")]
        let finite = if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2, checked just above.
            unsafe { self.step_avx2(couple_d1, couple_d2) }
        } else {
            self.step_kernel(couple_d1, couple_d2)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let finite = self.step_kernel(couple_d1, couple_d2);
        self.steps_done += 1;
        if finite {
            Ok(())
        } else {
            Err(Error::new(format!(
                "the simulation diverged at step {} (t = {:.6} s): the rod's state is no longer finite",
                self.steps_done,
                self.time_s()
            )))
        }
    }

    /// The kernel compiled for AVX2, so its loops run four elements at a time.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn step_avx2(&mut self, couple_d1: &[f64], couple_d2: &[f64]) -> bool {
        self.step_kernel(couple_d1, couple_d2)
    }

    /// The step itself; returns whether the new velocities are all finite.
    #[inline(always)]
    fn step_kernel(&mut self, couple_d1: &[f64], couple_d2: &[f64]) -> bool {
        let model = &self.model;
        let n = model.elements;
        let dt = model.time_step_s;
        let half_dt = 0.5 * dt;
        let l_hat = model.element_length_m;
        let inv_l_hat = 1.0 / l_hat;
        let damping = (-model.damping_per_s * dt).exp();
        let [s0, s1, s2] = model.shear_stiffness;
        let [b0, b1, b2] = model.bend_stiffness;
        let [j0, j1, j2] = model.inertia;

        let [px, py, pz] = &mut self.position;
        let [vx, vy, vz] = &mut self.velocity;
        let (px, py, pz) = (&mut px[..=n], &mut py[..=n], &mut pz[..=n]);
        let (vx, vy, vz) = (&mut vx[..=n], &mut vy[..=n], &mut vz[..=n]);
        let [wx, wy, wz] = &mut self.omega;
        let (wx, wy, wz) = (&mut wx[..n], &mut wy[..n], &mut wz[..n]);
        let q = &mut self.directors;
        let length = &mut self.length[..n];
        let dilatation = &mut self.dilatation[..n];
        let [fx, fy, fz] = &mut self.force;
        let (fx, fy, fz) = (&mut fx[..n], &mut fy[..n], &mut fz[..n]);
        let [tx, ty, tz] = &mut self.torque;
        let (tx, ty, tz) = (&mut tx[..n], &mut ty[..n], &mut tz[..n]);
        let (couple_d1, couple_d2) = (&couple_d1[..n], &couple_d2[..n]);

        // 1. Half-step drift of the positions (the directors already lead by half a step).
        for i in 0..=n {
            px[i] += half_dt * vx[i];
            py[i] += half_dt * vy[i];
            pz[i] += half_dt * vz[i];
        }

        // 2a. Per element: stretch and shear, their force, and the torques local to the element.
        for e in 0..n {
            let (q0, q1, q2) = (q[0][e], q[1][e], q[2][e]);
            let (q3, q4, q5) = (q[3][e], q[4][e], q[5][e]);
            let (q6, q7, q8) = (q[6][e], q[7][e], q[8][e]);
            let (ex, ey, ez) = (px[e + 1] - px[e], py[e + 1] - py[e], pz[e + 1] - pz[e]);
            let l = (ex * ex + ey * ey + ez * ez).sqrt();
            let dil = l * inv_l_hat;
            length[e] = l;
            dilatation[e] = dil;
            // Edge in the element frame.
            let (a0, a1, a2) = (
                q0 * ex + q1 * ey + q2 * ez,
                q3 * ex + q4 * ey + q5 * ez,
                q6 * ex + q7 * ey + q8 * ez,
            );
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
            let c = l_hat / l;
            let (u0, u1, u2) = (a0 * c, a1 * c, a2 * c);
            let mut t0 = u1 * n2 - u2 * n1;
            let mut t1 = u2 * n0 - u0 * n2;
            let mut t2 = u0 * n1 - u1 * n0;
            // (J w / e) x w + (J w / e^2) de/dt
            let (w0, w1, w2) = (wx[e], wy[e], wz[e]);
            let (k0, k1, k2) = (j0 * w0 * inv_dil, j1 * w1 * inv_dil, j2 * w2 * inv_dil);
            t0 += k1 * w2 - k2 * w1;
            t1 += k2 * w0 - k0 * w2;
            t2 += k0 * w1 - k1 * w0;
            let (dvx, dvy, dvz) = (vx[e + 1] - vx[e], vy[e + 1] - vy[e], vz[e + 1] - vz[e]);
            let dil_rate = (ex * dvx + ey * dvy + ez * dvz) / (l * l_hat);
            let r = dil_rate * inv_dil;
            tx[e] = t0 + k0 * r + couple_d1[e];
            ty[e] = t1 + k1 * r + couple_d2[e];
            tz[e] = t2 + k2 * r;
        }

        // 2b. Per Voronoi region: bending and twist.
        {
            let [dx, dy, dz] = &mut self.bend_difference;
            let (dx, dy, dz) = (&mut dx[..n - 1], &mut dy[..n - 1], &mut dz[..n - 1]);
            let [ax, ay, az] = &mut self.bend_average;
            let (ax, ay, az) = (&mut ax[..n - 1], &mut ay[..n - 1], &mut az[..n - 1]);
            for j in 0..n - 1 {
                let prev: [f64; 9] = std::array::from_fn(|k| q[k][j]);
                let next: [f64; 9] = std::array::from_fn(|k| q[k][j + 1]);
                let phi = relative_rotation_vector(&prev, &next);
                let (k0, k1, k2) = (phi[0] * inv_l_hat, phi[1] * inv_l_hat, phi[2] * inv_l_hat);
                let (c0, c1, c2) = (b0 * k0, b1 * k1, b2 * k2);
                let eps = 0.5 * (length[j] + length[j + 1]) * inv_l_hat;
                let inv_eps3 = 1.0 / (eps * eps * eps);
                dx[j] = c0 * inv_eps3;
                dy[j] = c1 * inv_eps3;
                dz[j] = c2 * inv_eps3;
                let g = l_hat * inv_eps3;
                ax[j] = 0.5 * (k1 * c2 - k2 * c1) * g;
                ay[j] = 0.5 * (k2 * c0 - k0 * c2) * g;
                az[j] = 0.5 * (k0 * c1 - k1 * c0) * g;
            }
            // Delta and Average onto elements, with zero beyond the ends.
            tx[0] += dx[0] + ax[0];
            ty[0] += dy[0] + ay[0];
            tz[0] += dz[0] + az[0];
            for e in 1..n - 1 {
                tx[e] += (dx[e] - dx[e - 1]) + (ax[e] + ax[e - 1]);
                ty[e] += (dy[e] - dy[e - 1]) + (ay[e] + ay[e - 1]);
                tz[e] += (dz[e] - dz[e - 1]) + (az[e] + az[e - 1]);
            }
            tx[n - 1] += -dx[n - 2] + ax[n - 2];
            ty[n - 1] += -dy[n - 2] + ay[n - 2];
            tz[n - 1] += -dz[n - 2] + az[n - 2];
        }

        // 3. Kick, clamp, damp. Element 0 and node 0 are clamped at rest.
        let mut sum = 0.0;
        let (ij0, ij1, ij2) = (dt / j0, dt / j1, dt / j2);
        wx[0] = 0.0;
        wy[0] = 0.0;
        wz[0] = 0.0;
        for e in 1..n {
            let d = dilatation[e];
            wx[e] = (wx[e] + ij0 * d * tx[e]) * damping;
            wy[e] = (wy[e] + ij1 * d * ty[e]) * damping;
            wz[e] = (wz[e] + ij2 * d * tz[e]) * damping;
            sum += wx[e] + wy[e] + wz[e];
        }
        let mass = &model.node_mass_kg[..=n];
        let gravity = model.gravity_m_s2;
        vx[0] = 0.0;
        vy[0] = 0.0;
        vz[0] = 0.0;
        for i in 1..=n {
            let (gx, gy, gz) = if i < n {
                (fx[i] - fx[i - 1], fy[i] - fy[i - 1], fz[i] - fz[i - 1])
            } else {
                (-fx[i - 1], -fy[i - 1], -fz[i - 1])
            };
            let step = dt / mass[i];
            vx[i] = (vx[i] + step * gx) * damping;
            vy[i] = (vy[i] + step * gy) * damping;
            vz[i] = (vz[i] + step * (gz - mass[i] * gravity)) * damping;
            sum += vx[i] + vy[i] + vz[i];
        }

        // 4. Second half-step drift of the positions; the directors turn a full step,
        //    which is this step's second half and the next step's first.
        for i in 1..=n {
            px[i] += half_dt * vx[i];
            py[i] += half_dt * vy[i];
            pz[i] += half_dt * vz[i];
        }
        for e in 1..n {
            let r = exp_rotation([dt * wx[e], dt * wy[e], dt * wz[e]]);
            let old: [f64; 9] = std::array::from_fn(|k| q[k][e]);
            let new = mat_mul(&r, &old);
            for k in 0..9 {
                q[k][e] = new[k];
            }
        }
        sum.is_finite()
    }
}

/// The parts of a rod's mechanical energy, in J.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RodEnergy {
    pub translational: f64,
    pub rotational: f64,
    pub bend_twist: f64,
    pub shear_stretch: f64,
    pub gravitational: f64,
}

impl RodEnergy {
    /// The sum of all parts.
    pub fn total(&self) -> f64 {
        self.translational
            + self.rotational
            + self.bend_twist
            + self.shear_stretch
            + self.gravitational
    }
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn mat_vec(m: &[f64; 9], v: [f64; 3]) -> [f64; 3] {
    [
        m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
        m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
        m[6] * v[0] + m[7] * v[1] + m[8] * v[2],
    ]
}
