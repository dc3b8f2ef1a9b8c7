//! The quantities a recording plots, computed from the simulator's state: the actuation the
//! arm receives, the tip speed, the rod's bending energy, and the release's speed and angle.

use crate::actuation::{Actuation, Tau, TimeProfile};
use crate::rod::rotation::relative_rotation_vector;
use crate::rod::{Rod, RodModel};

/// The names of the six control values, in the order of [`Tau`].
pub const CONTROL_NAMES: [&str; 6] = ["a1", "a2", "a3", "b1", "b2", "b3"];

/// The six control values the arm receives at `t_s` after the ramps of the time profile:
/// a_k(t) = w_ru(t) tau_ru_k + w_fw(t) tau_k, the knot values of the couple's spatial profiles
/// (the couple density at the knot is k a_k(t)). The simulator samples the same weights at the
/// middle of each step.
pub fn control_values(profile: &TimeProfile, actuation: &Actuation, t_s: f64) -> Tau {
    let (w_ru, w_fw) = profile.weights(t_s);
    std::array::from_fn(|k| w_ru * actuation.run_up[k] + w_fw * actuation.forward[k])
}

/// |v| in m/s.
pub fn speed_m_s(velocity_m_s: [f64; 3]) -> f64 {
    let [x, y, z] = velocity_m_s;
    (x * x + y * y + z * z).sqrt()
}

/// The elevation of a velocity above the horizontal plane, atan2(v_z, |v_xy|), in degrees.
pub fn elevation_deg(velocity_m_s: [f64; 3]) -> f64 {
    let [x, y, z] = velocity_m_s;
    z.atan2(x.hypot(y)).to_degrees()
}

/// The bending (and twist) energy in J of a rod whose n elements have the director frames
/// `directors` (rows d1, d2, d3), as PyElastica's `compute_bending_energy`: the sum over the
/// n - 1 interior Voronoi regions of 1/2 kappa^T B kappa D_hat, kappa the rotation vector of
/// Q_(j+1) Q_j^T over D_hat (the rest curvature is zero), B = diag(E I, E I, 2 G I).
///
/// A rod bent to a constant curvature kappa about d1 gives 1/2 E I kappa^2 (n - 1) l_hat: the
/// Voronoi regions cover the length but for a half element at each end.
pub fn bending_energy_j(model: &RodModel, directors: &[[f64; 9]]) -> f64 {
    let l_hat = model.element_length_m;
    let b = model.bend_stiffness;
    directors
        .windows(2)
        .map(|pair| {
            let kappa = relative_rotation_vector(&pair[0], &pair[1]).map(|p| p / l_hat);
            let b_kappa = [0, 1, 2].map(|k| b[k] * kappa[k]);
            0.5 * (kappa[0] * b_kappa[0] + kappa[1] * b_kappa[1] + kappa[2] * b_kappa[2]) * l_hat
        })
        .sum()
}

/// [`bending_energy_j`] of a rod at its current step.
pub fn rod_bending_energy_j(rod: &Rod) -> f64 {
    let directors: Vec<[f64; 9]> = (0..rod.model().elements)
        .map(|e| rod.directors(e))
        .collect();
    bending_energy_j(rod.model(), &directors)
}
