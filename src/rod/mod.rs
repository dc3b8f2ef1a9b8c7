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

mod kernels;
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
    /// dt / m_i per node.
    step_over_mass: Vec<f64>,
    /// dt / J per element axis.
    step_over_inertia: [f64; 3],
    /// exp(-gamma dt): the damper's factor per step.
    damping_factor: f64,
    steps_done: usize,
    position: Soa3,
    velocity: Soa3,
    /// Directors half a step ahead of the positions (see the module docs): entry k of the
    /// row-major frame of element e at `directors[k * n + e]`.
    directors: Vec<f64>,
    omega: Soa3,
    // Scratch, per element.
    length: Vec<f64>,
    dilatation: Vec<f64>,
    force: Soa3,
    torque: Soa3,
    // Scratch, per Voronoi region: Delta and Average terms of the bending torque.
    bend_difference: Soa3,
    bend_average: Soa3,
    /// Scratch: the rotation vector between neighbouring elements (kappa * D_hat).
    rotation_vector: Soa3,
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
        let directors = REST_DIRECTORS
            .iter()
            .flat_map(|&value| std::iter::repeat_n(value, n))
            .collect();
        Rod {
            step_over_mass: model
                .node_mass_kg
                .iter()
                .map(|m| model.time_step_s / m)
                .collect(),
            step_over_inertia: model.inertia.map(|j| model.time_step_s / j),
            damping_factor: (-model.damping_per_s * model.time_step_s).exp(),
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
            rotation_vector: soa(n - 1),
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
        std::array::from_fn(|k| self.directors[k * self.model.elements + e])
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
        for (component, value) in self.velocity.iter_mut().zip(v) {
            component[i] = value;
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
        for (component, value) in self.omega.iter_mut().zip(w) {
            component[e] = value;
        }
        let n = self.model.elements;
        for (k, value) in lead.into_iter().enumerate() {
            self.directors[k * n + e] = value;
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
        let damping = self.damping_factor;

        // 1. Half-step drift of the positions (the directors already lead by half a step).
        for k in 0..3 {
            kernels::drift(&mut self.position[k], &self.velocity[k], half_dt);
        }

        // 2. Loads at t + dt/2: per element, then bending per Voronoi region.
        let constants = kernels::ElementConstants {
            element_length_m: model.element_length_m,
            shear_stiffness: model.shear_stiffness,
            inertia: model.inertia,
        };
        let [fx, fy, fz] = &mut self.force;
        let [tx, ty, tz] = &mut self.torque;
        kernels::element_loads(
            &constants,
            frames(&self.directors, n),
            soa3(&self.position),
            soa3(&self.velocity),
            soa3(&self.omega),
            couple_d1,
            couple_d2,
            &mut self.length,
            &mut self.dilatation,
            fx,
            fy,
            fz,
            tx,
            ty,
            tz,
        );
        let [kx, ky, kz] = &mut self.rotation_vector;
        kernels::neighbour_rotations(frames(&self.directors, n), kx, ky, kz);
        let [dx, dy, dz] = &mut self.bend_difference;
        let [ax, ay, az] = &mut self.bend_average;
        kernels::bending_terms(
            model.element_length_m,
            model.bend_stiffness,
            soa3(&self.rotation_vector),
            &self.length,
            dx,
            dy,
            dz,
            ax,
            ay,
            az,
        );
        kernels::spread_onto_elements(dx, ax, tx);
        kernels::spread_onto_elements(dy, ay, ty);
        kernels::spread_onto_elements(dz, az, tz);

        // 3. Kick, clamp and damp.
        let [wx, wy, wz] = &mut self.omega;
        let finite_w = kernels::kick_elements(
            self.step_over_inertia,
            damping,
            &self.dilatation,
            soa3(&self.torque),
            wx,
            wy,
            wz,
        );
        let [vx, vy, vz] = &mut self.velocity;
        let finite_v = kernels::kick_nodes(
            &self.step_over_mass,
            dt * model.gravity_m_s2,
            damping,
            soa3(&self.force),
            vx,
            vy,
            vz,
        );

        // 4. Second half-step drift of the positions; the directors turn a full step,
        //    which is this step's second half and the next step's first.
        for k in 0..3 {
            kernels::drift(&mut self.position[k], &self.velocity[k], half_dt);
        }
        let mut columns = self.directors.chunks_exact_mut(n);
        let mut column = || columns.next().expect("nine director columns");
        kernels::turn_directors(
            dt,
            soa3(&self.omega),
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
            column(),
        );
        finite_w && finite_v
    }
}

fn soa3(v: &Soa3) -> kernels::Vec3s<'_> {
    kernels::Vec3s {
        x: &v[0],
        y: &v[1],
        z: &v[2],
    }
}

fn frames(directors: &[f64], n: usize) -> kernels::Frames<'_> {
    std::array::from_fn(|k| &directors[k * n..(k + 1) * n])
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
