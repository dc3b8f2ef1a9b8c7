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
//! The two half-drifts of consecutive steps use the same velocities, so the rod keeps its
//! positions and directors half a step ahead (drift 4 of one step followed at once by drift 1
//! of the next): the positions are stored at both the full step and half a step on, and the
//! directors turn once per step by the composed full-step rotation; [`Rod::directors`] gives
//! the frames at the full step. State is stored component by component (structure of arrays,
//! padded to whole vector lanes) so the per-element loops vectorise; nothing allocates while
//! stepping.

mod kernels;
pub(crate) mod lanes;
pub mod rotation;

use crate::scenario::Scenario;
use crate::simd::Isa;
use crate::{Error, Result};
use rotation::{relative_rotation_vector, turn};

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
///
/// Every array has `width + next` entries, `width` being the entries the step's loops run
/// over in whole vector lanes without a scalar remainder, and `next` the entries from one node
/// (or element) to the next (the `+ next` lets a loop read its neighbour past `width`). One
/// rod: `next` = 1 and `width` the n + 1 nodes rounded up to a whole number of the widest
/// registers ([`lanes::WIDE`] lanes). A batch of K throws ([`RodBatch`], K the lanes of the
/// step kernel's register): `next` = K, entry `K i + l` is node i of throw l, and `width` is
/// K (n + 1). The padding
/// beyond node n and element n - 1 is inert: nodes at rest with zero mass factor and
/// gravity, elements in the rest frame at zero angular velocity, loads zeroed.
#[derive(Debug, Clone)]
pub struct Rod {
    model: RodModel,
    /// Entries per loop, a multiple of the lanes.
    width: usize,
    /// Entries from one node to the next: 1, or the throws of a batch.
    next: usize,
    /// dt / m_i per node; zero for the clamped node 0 and the padding.
    step_over_mass: Vec<f64>,
    /// dt g per node; zero for node 0 and the padding.
    gravity_step: Vec<f64>,
    /// dt / J per element axis.
    step_over_inertia: [f64; 3],
    /// exp(-gamma dt): the damper's factor per step.
    damping_factor: f64,
    /// 1 for the n - 1 Voronoi regions, 0 for the padding.
    real_region: Vec<f64>,
    steps_done: usize,
    /// Node positions at the current step.
    position: Soa3,
    /// Node positions half a step ahead, x + dt/2 v: where the next step's loads are taken.
    position_ahead: Soa3,
    velocity: Soa3,
    /// Directors half a step ahead of the positions (see the module docs): entry k of the
    /// row-major frame at entry j (element j of one rod) at `directors[k * (width + next) + j]`.
    directors: Vec<f64>,
    omega: Soa3,
    /// The external couples of the step, copied into padded arrays.
    couple_d1: Vec<f64>,
    couple_d2: Vec<f64>,
    // Scratch, per element.
    length: Vec<f64>,
    dilatation: Vec<f64>,
    /// f_e of element e one node on (node 0's entries stay zero).
    force: Soa3,
    torque: Soa3,
    // Scratch, per Voronoi region j one node on (node 0's entries stay zero): the Delta and
    // Average terms of the bending torque.
    bend_difference: Soa3,
    bend_average: Soa3,
}

impl Rod {
    /// A straight rod at rest, hanging from the origin along -z.
    pub fn new(model: RodModel) -> Rod {
        let width = (model.elements + 1).div_ceil(lanes::WIDE) * lanes::WIDE;
        Rod::laid_out(model, width, 1)
    }

    /// The rest state in a layout (see [`Rod`]).
    fn laid_out(model: RodModel, width: usize, next: usize) -> Rod {
        let n = model.elements;
        let l_hat = model.element_length_m;
        let dt = model.time_step_s;
        let len = width + next;
        let soa = || [vec![0.0; len], vec![0.0; len], vec![0.0; len]];
        // The padding nodes continue the straight line, so that padding elements keep a
        // finite nonzero length.
        let mut position = soa();
        for (entry, z) in position[2].iter_mut().enumerate() {
            *z = -((entry / next) as f64) * l_hat;
        }
        let velocity = soa();
        let position_ahead =
            std::array::from_fn(|k| kernels::drifted(&position[k], &velocity[k], 0.5 * dt));
        let directors = REST_DIRECTORS
            .iter()
            .flat_map(|&value| std::iter::repeat_n(value, len))
            .collect();
        let real_node = |i: usize| (1..=n).contains(&i);
        Rod {
            width,
            next,
            step_over_mass: (0..len)
                .map(|entry| {
                    let i = entry / next;
                    if real_node(i) {
                        dt / model.node_mass_kg[i]
                    } else {
                        0.0
                    }
                })
                .collect(),
            gravity_step: (0..len)
                .map(|entry| {
                    if real_node(entry / next) {
                        dt * model.gravity_m_s2
                    } else {
                        0.0
                    }
                })
                .collect(),
            step_over_inertia: model.inertia.map(|j| dt / j),
            damping_factor: (-model.damping_per_s * dt).exp(),
            real_region: (0..len)
                .map(|entry| if entry / next + 1 < n { 1.0 } else { 0.0 })
                .collect(),
            model,
            steps_done: 0,
            position,
            position_ahead,
            velocity,
            directors,
            omega: soa(),
            couple_d1: vec![0.0; len],
            couple_d2: vec![0.0; len],
            length: vec![l_hat; len],
            dilatation: vec![1.0; len],
            force: soa(),
            torque: soa(),
            bend_difference: soa(),
            bend_average: soa(),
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
        self.position.each_ref().map(|c| c[i * self.next])
    }

    /// Velocity of node `i`.
    pub fn node_velocity(&self, i: usize) -> [f64; 3] {
        self.velocity.each_ref().map(|c| c[i * self.next])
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
        self.omega.each_ref().map(|c| c[e * self.next])
    }

    fn leading_directors(&self, e: usize) -> [f64; 9] {
        let stride = self.width + self.next;
        std::array::from_fn(|k| self.directors[k * stride + e * self.next])
    }

    /// The director frame of element `e` at the current step (rows d1, d2, d3).
    pub fn directors(&self, e: usize) -> [f64; 9] {
        let w = self.angular_velocity(e);
        let h = -0.5 * self.model.time_step_s;
        turn([h * w[0], h * w[1], h * w[2]], &self.leading_directors(e))
    }

    /// Sets the velocity of node `i` (for initial conditions; node 0 stays clamped).
    pub fn set_node_velocity(&mut self, i: usize, v: [f64; 3]) {
        if i == 0 {
            return;
        }
        let i = i * self.next;
        let h = 0.5 * self.model.time_step_s;
        let components = self.velocity.iter_mut().zip(&mut self.position_ahead);
        for (((velocity, ahead), position), value) in components.zip(&self.position).zip(v) {
            velocity[i] = value;
            // As the step's drift computes it.
            ahead[i] = h.mul_add(value, position[i]);
        }
    }

    /// Sets the angular velocity of element `e`, in its frame (element 0 stays clamped).
    pub fn set_angular_velocity(&mut self, e: usize, w: [f64; 3]) {
        if e == 0 {
            return;
        }
        let current = self.directors(e);
        let h = 0.5 * self.model.time_step_s;
        let lead = turn([h * w[0], h * w[1], h * w[2]], &current);
        let (stride, e) = (self.width + self.next, e * self.next);
        for (component, value) in self.omega.iter_mut().zip(w) {
            component[e] = value;
        }
        for (k, value) in lead.into_iter().enumerate() {
            self.directors[k * stride + e] = value;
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
            energy.gravitational += m.node_mass_kg[i] * m.gravity_m_s2 * self.node_position(i)[2];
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
        debug_assert_eq!(self.next, 1, "a batch steps through RodBatch::step");
        self.couple_d1[..n].copy_from_slice(couple_d1);
        self.couple_d2[..n].copy_from_slice(couple_d2);
        if self.advance()[0] {
            Ok(())
        } else {
            Err(self.diverged())
        }
    }

    /// The error of a state that stopped being finite at this step.
    fn diverged(&self) -> Error {
        Error::diverged(format!(
            "the simulation diverged at step {} (t = {:.6} s): the rod's state is no longer finite",
            self.steps_done,
            self.time_s()
        ))
    }

    /// One step in this rod's layout on the fastest kernel the CPU has (every kernel computes
    /// the same bits). Per lane l, whether the new velocities are all finite: of throw l in a
    /// batch; for one rod, whether the whole rod's are, in every lane.
    fn advance(&mut self) -> [bool; lanes::WIDE] {
        let one_rod = self.next == 1;
        let kernel = step_kernel();
        debug_assert!(
            one_rod || self.next == lanes_of(kernel),
            "a batch of the kernel's lanes"
        );
        let finite = match (kernel, one_rod) {
            // SAFETY (both): step_kernel() found the CPU's AVX-512F (with its FMA).
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, true) => widen(unsafe { self.step_avx512::<8, 1>() }, true),
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, false) => unsafe { self.step_avx512::<8, 8>() },
            // SAFETY (both): step_kernel() found the CPU's AVX2 and FMA.
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2Fma, true) => widen(unsafe { self.step_avx2_fma::<4, 1>() }, true),
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2Fma, false) => widen(unsafe { self.step_avx2_fma::<4, 4>() }, false),
            (_, true) => widen(self.step_kernel::<4, 1>(), true),
            (_, false) => widen(self.step_kernel::<4, 4>(), false),
        };
        self.steps_done += 1;
        finite
    }

    /// The kernel compiled for AVX2 and FMA, so four lanes are one register and each
    /// multiply-add one instruction. (Without FMA hardware the kernel's fused multiply-adds
    /// are library calls: same results, slower.)
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn step_avx2_fma<const W: usize, const NEXT: usize>(&mut self) -> [bool; W] {
        self.step_kernel::<W, NEXT>()
    }

    /// The kernel compiled for AVX-512F (which has FMA), so eight lanes are one register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx2,fma")]
    unsafe fn step_avx512<const W: usize, const NEXT: usize>(&mut self) -> [bool; W] {
        self.step_kernel::<W, NEXT>()
    }

    /// The step itself, with the external couples already in place; returns per lane whether
    /// the new velocities are all finite.
    #[inline(always)]
    fn step_kernel<const W: usize, const NEXT: usize>(&mut self) -> [bool; W] {
        let model = &self.model;
        let n = model.elements;
        // Every array cut to exactly `len` entries once here, so that the kernels' own
        // slicing is checked against the same known length and folds away.
        let chunks = self.width / W;
        let width = chunks * W;
        let len = width + NEXT;
        let dt = model.time_step_s;
        let damping = self.damping_factor;

        // 1. The positions and directors already lead by half a step (the previous step's
        //    last drift): loads at t + dt/2, per element, then bending per Voronoi region.
        let constants = kernels::ElementConstants {
            element_length_m: model.element_length_m,
            shear_stiffness: model.shear_stiffness,
            inertia: model.inertia,
        };
        let frames = frames(&self.directors, len);
        kernels::element_loads::<W, NEXT>(
            &constants,
            chunks,
            n,
            frames,
            soa3(&self.position_ahead, len),
            soa3(&self.velocity, len),
            soa3(&self.omega, len),
            &self.couple_d1[..len],
            &self.couple_d2[..len],
            &mut self.length[..len],
            &mut self.dilatation[..len],
            soa3_mut(&mut self.force, len),
            soa3_mut(&mut self.torque, len),
        );
        kernels::bending_terms::<W, NEXT>(
            model.element_length_m,
            model.bend_stiffness,
            chunks,
            n - 1,
            &self.real_region[..len],
            frames,
            &self.length[..len],
            soa3_mut(&mut self.bend_difference, len),
            soa3_mut(&mut self.bend_average, len),
        );

        // 2. Kick, clamp and damp; the nodes drift to the full step and half a step on.
        let finite_w = kernels::kick_elements::<W, NEXT>(
            self.step_over_inertia,
            damping,
            chunks,
            &self.dilatation[..len],
            soa3(&self.torque, len),
            soa3(&self.bend_difference, len),
            soa3(&self.bend_average, len),
            soa3_mut(&mut self.omega, len),
        );
        let finite_v = kernels::kick_and_drift_nodes::<W, NEXT>(
            &self.step_over_mass[..len],
            &self.gravity_step[..len],
            damping,
            0.5 * dt,
            chunks,
            soa3(&self.force, len),
            soa3_mut(&mut self.velocity, len),
            soa3_mut(&mut self.position, len),
            soa3_mut(&mut self.position_ahead, len),
        );

        // 3. The directors turn a full step: this step's second half and the next step's first.
        let mut columns = self.directors.chunks_exact_mut(len);
        let columns = std::array::from_fn(|_| columns.next().expect("nine director columns"));
        kernels::turn_directors::<W>(dt, chunks, soa3(&self.omega, len), columns);
        std::array::from_fn(|l| finite_w.0[l].is_finite() && finite_v.0[l].is_finite())
    }
}

/// Finiteness per lane of a narrower step, in [`lanes::WIDE`] lanes: for one rod, whether all
/// of its lanes are finite, in every lane; for a batch, lane by lane (the lanes past `W`, which
/// hold no throw, true).
fn widen<const W: usize>(finite: [bool; W], one_rod: bool) -> [bool; lanes::WIDE] {
    if one_rod {
        [finite.iter().all(|&f| f); lanes::WIDE]
    } else {
        std::array::from_fn(|l| l >= W || finite[l])
    }
}

/// The f64 lanes of a step kernel's register on `isa`: the throws of a batch.
fn lanes_of(isa: Isa) -> usize {
    match isa {
        Isa::Avx512 => lanes::WIDE,
        Isa::Avx2Fma | Isa::Portable => lanes::LANES,
    }
}

/// The fastest step this CPU has ([`Isa::widest`]), found once; `ELASTOSS_STEP_KERNEL`
/// (`avx2` or `portable`) asks for a slower one, which is how the tests check that every path
/// computes the same bits.
fn step_kernel() -> Isa {
    static KERNEL: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
    *KERNEL.get_or_init(|| {
        let asked = std::env::var("ELASTOSS_STEP_KERNEL").unwrap_or_default();
        let widest = Isa::widest();
        Isa::from_name(&asked).map_or(widest, |asked| widest.narrower(asked))
    })
}

/// The step this process runs: "avx512", "avx2" (with FMA) or "portable".
pub fn step_kernel_name() -> &'static str {
    step_kernel().name()
}

/// Throws of one rod model stepped together, one per vector lane (see [`Rod`]), as many as the
/// step kernel's register holds ([`RodBatch::throws`]: 8 with AVX-512, 4 otherwise): each of a step's operations works on the same element of every throw at once, so
/// the lanes fill the register with no padding and no reduction across throws. A lane computes
/// bit for bit what [`Rod`] computes for the same throw alone; a lane that stops being finite
/// is reported alone and the others go on.
#[derive(Debug, Clone)]
pub struct RodBatch {
    rod: Rod,
}

impl RodBatch {
    /// Throws in a batch on this CPU.
    pub fn throws() -> usize {
        lanes_of(step_kernel())
    }

    /// [`RodBatch::throws`] straight rods at rest, as [`Rod::new`].
    pub fn new(model: RodModel) -> RodBatch {
        let throws = RodBatch::throws();
        let width = throws * (model.elements + 1);
        RodBatch {
            rod: Rod::laid_out(model, width, throws),
        }
    }

    /// Steps taken since construction (by every throw).
    pub fn steps_done(&self) -> usize {
        self.rod.steps_done
    }

    /// Simulated time since construction.
    pub fn time_s(&self) -> f64 {
        self.rod.time_s()
    }

    /// Position of throw `lane`'s tip.
    pub fn tip_position(&self, lane: usize) -> [f64; 3] {
        let entry = self.rod.model.elements * self.rod.next + lane;
        self.rod.position.each_ref().map(|c| c[entry])
    }

    /// Velocity of throw `lane`'s tip.
    pub fn tip_velocity(&self, lane: usize) -> [f64; 3] {
        let entry = self.rod.model.elements * self.rod.next + lane;
        self.rod.velocity.each_ref().map(|c| c[entry])
    }

    /// The external couples of the next step (N*m, about d1 and d2 of the element), to set:
    /// element e of throw l at entry `throws e + l`. They stay as set until set again.
    pub fn couples_mut(&mut self) -> (&mut [f64], &mut [f64]) {
        let n = self.rod.model.elements * self.rod.next;
        (&mut self.rod.couple_d1[..n], &mut self.rod.couple_d2[..n])
    }

    /// One step of every throw with the couples set ([`RodBatch::couples_mut`]). Returns the
    /// throws whose state stopped being finite at this step, each with the error [`Rod::step`]
    /// gives that throw alone.
    pub fn step(&mut self) -> Vec<(usize, Error)> {
        let throws = self.rod.next;
        let finite = self.rod.advance();
        (0..throws)
            .filter(|&lane| !finite[lane])
            .map(|lane| (lane, self.rod.diverged()))
            .collect()
    }
}

fn soa3(v: &Soa3, len: usize) -> kernels::Vec3s<'_> {
    kernels::Vec3s {
        x: &v[0][..len],
        y: &v[1][..len],
        z: &v[2][..len],
    }
}

fn soa3_mut(v: &mut Soa3, len: usize) -> kernels::Vec3sMut<'_> {
    let [x, y, z] = v;
    kernels::Vec3sMut {
        x: &mut x[..len],
        y: &mut y[..len],
        z: &mut z[..len],
    }
}

fn frames(directors: &[f64], stride: usize) -> kernels::Frames<'_> {
    std::array::from_fn(|k| &directors[k * stride..(k + 1) * stride])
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
