//! The viewport's camera: a perspective view that orbits, pans and zooms around a look-at
//! point, projects world points (metres, z up) into an [`egui::Rect`] and casts rays from the
//! screen back onto the ground plane for picking targets.
//!
//! The eye sits at `target + distance (cos pitch cos yaw, cos pitch sin yaw, sin pitch)`; its
//! right vector is horizontal, so the straight-down [`Camera::top`] view is well defined.

use egui::{Pos2, Rect, Vec2};

/// Closest depth drawn: segments crossing it are clipped, points behind it are not shown.
const NEAR_M: f64 = 0.02;
/// Pitch limits for orbiting: never quite flat, never past straight down.
const PITCH_MIN_RAD: f64 = -0.2;
const PITCH_MAX_RAD: f64 = std::f64::consts::FRAC_PI_2;
const DISTANCE_MIN_M: f64 = 0.3;
const DISTANCE_MAX_M: f64 = 50.0;

/// An orbit camera in world coordinates (metres; z up; the arm hangs from the origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The point the camera looks at and orbits around.
    pub target_m: [f64; 3],
    /// Azimuth of the eye around the vertical through the target.
    pub yaw_rad: f64,
    /// Elevation of the eye above the target's horizontal plane.
    pub pitch_rad: f64,
    /// Eye to target.
    pub distance_m: f64,
    /// Vertical field of view.
    pub fov_y_rad: f64,
}

/// A ray from the eye through a screen point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin_m: [f64; 3],
    /// Unit direction.
    pub direction: [f64; 3],
}

/// The orthonormal basis of the view: right, up and forward (into the screen).
struct Basis {
    eye: [f64; 3],
    right: [f64; 3],
    up: [f64; 3],
    forward: [f64; 3],
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn normalize(a: [f64; 3]) -> [f64; 3] {
    scale(a, 1.0 / dot(a, a).sqrt())
}

impl Camera {
    /// The default three-quarter view over the workspace.
    pub fn orbit() -> Camera {
        Camera {
            target_m: [0.0, 0.0, -1.0],
            yaw_rad: (-60.0f64).to_radians(),
            pitch_rad: 35.0f64.to_radians(),
            distance_m: 5.5,
            fov_y_rad: 45.0f64.to_radians(),
        }
    }

    /// From the side (along +y), level with the arm: the swing and the flight's arc.
    pub fn side() -> Camera {
        Camera {
            target_m: [0.0, 0.0, -0.9],
            yaw_rad: (-90.0f64).to_radians(),
            pitch_rad: 0.0,
            distance_m: 5.5,
            fov_y_rad: 45.0f64.to_radians(),
        }
    }

    /// Straight down on the ground plane, +x to the right and +y up the screen.
    pub fn top() -> Camera {
        Camera {
            target_m: [0.0, 0.0, -1.5],
            yaw_rad: (-90.0f64).to_radians(),
            pitch_rad: PITCH_MAX_RAD,
            distance_m: 6.5,
            fov_y_rad: 45.0f64.to_radians(),
        }
    }

    fn basis(&self) -> Basis {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        let towards_eye = [cp * cy, cp * sy, sp];
        let eye = add(self.target_m, scale(towards_eye, self.distance_m));
        let forward = scale(towards_eye, -1.0);
        let right = [-sy, cy, 0.0];
        let up = cross(right, forward);
        Basis {
            eye,
            right,
            up,
            forward,
        }
    }

    /// The eye's position.
    pub fn eye_m(&self) -> [f64; 3] {
        self.basis().eye
    }

    /// Pixels per unit of tan(angle): the focal length in points for `rect`.
    fn focal(rect: Rect, fov_y_rad: f64) -> f64 {
        0.5 * rect.height() as f64 / (0.5 * fov_y_rad).tan()
    }

    /// `p` in view coordinates (right, up, depth).
    fn view(&self, basis: &Basis, p: [f64; 3]) -> [f64; 3] {
        let rel = sub(p, basis.eye);
        [
            dot(rel, basis.right),
            dot(rel, basis.up),
            dot(rel, basis.forward),
        ]
    }

    fn screen_of(&self, rect: Rect, v: [f64; 3]) -> Pos2 {
        let f = Self::focal(rect, self.fov_y_rad);
        let c = rect.center();
        Pos2::new(
            (c.x as f64 + f * v[0] / v[2]) as f32,
            (c.y as f64 - f * v[1] / v[2]) as f32,
        )
    }

    /// Where the world point `p_m` appears in `rect`; `None` when it is behind the eye.
    pub fn project(&self, rect: Rect, p_m: [f64; 3]) -> Option<Pos2> {
        let v = self.view(&self.basis(), p_m);
        (v[2] > NEAR_M).then(|| self.screen_of(rect, v))
    }

    /// The part of the segment a-b in front of the eye, on screen.
    pub fn project_segment(&self, rect: Rect, a_m: [f64; 3], b_m: [f64; 3]) -> Option<[Pos2; 2]> {
        let basis = self.basis();
        let (mut a, mut b) = (self.view(&basis, a_m), self.view(&basis, b_m));
        if a[2] <= NEAR_M && b[2] <= NEAR_M {
            return None;
        }
        let clip = |front: [f64; 3], back: [f64; 3]| {
            let s = (NEAR_M - front[2]) / (back[2] - front[2]);
            add(front, scale(sub(back, front), s))
        };
        if a[2] <= NEAR_M {
            a = clip(b, a);
        } else if b[2] <= NEAR_M {
            b = clip(a, b);
        }
        Some([self.screen_of(rect, a), self.screen_of(rect, b)])
    }

    /// Screen points per metre for a length lying across the view at `p_m` (for drawing the
    /// arm's radius and the object to scale); 0 behind the eye.
    pub fn points_per_metre(&self, rect: Rect, p_m: [f64; 3]) -> f32 {
        let depth = self.view(&self.basis(), p_m)[2];
        if depth <= NEAR_M {
            return 0.0;
        }
        (Self::focal(rect, self.fov_y_rad) / depth) as f32
    }

    /// The ray from the eye through the screen point `screen`.
    pub fn ray(&self, rect: Rect, screen: Pos2) -> Ray {
        let basis = self.basis();
        let f = Self::focal(rect, self.fov_y_rad);
        let c = rect.center();
        let dx = (screen.x - c.x) as f64 / f;
        let dy = -(screen.y - c.y) as f64 / f;
        let direction = normalize(add(
            basis.forward,
            add(scale(basis.right, dx), scale(basis.up, dy)),
        ));
        Ray {
            origin_m: basis.eye,
            direction,
        }
    }

    /// The point (x, y) of the ground plane z = `ground_z_m` under the screen point, or `None`
    /// when the ray does not meet the plane in front of the eye (above the horizon).
    pub fn pick_ground(&self, rect: Rect, screen: Pos2, ground_z_m: f64) -> Option<[f64; 2]> {
        let ray = self.ray(rect, screen);
        let t = (ground_z_m - ray.origin_m[2]) / ray.direction[2];
        (t.is_finite() && t > 0.0).then(|| {
            [
                ray.origin_m[0] + t * ray.direction[0],
                ray.origin_m[1] + t * ray.direction[1],
            ]
        })
    }

    /// The height z on the vertical line through `base` (x, y) that the screen point points
    /// at: where the ray from the eye passes closest to that line. `None` when the line is
    /// seen end-on (looking straight down or up) or the point lies behind the eye.
    ///
    /// With the ray o + s d (|d| = 1) and the line (bx, by, 0) + z e_z, w = o - (bx, by, 0):
    /// the closest z is (w_z - d_z (d . w)) / (1 - d_z^2).
    pub fn pick_height(&self, rect: Rect, screen: Pos2, base: [f64; 2]) -> Option<f64> {
        let ray = self.ray(rect, screen);
        let d = ray.direction;
        let w = [
            ray.origin_m[0] - base[0],
            ray.origin_m[1] - base[1],
            ray.origin_m[2],
        ];
        let end_on = 1.0 - d[2] * d[2];
        if end_on < 1e-6 {
            return None;
        }
        let d_w = d[0] * w[0] + d[1] * w[1] + d[2] * w[2];
        let z = (w[2] - d[2] * d_w) / end_on;
        // The ray's parameter at the closest point: in front of the eye.
        let s = z * d[2] - d_w;
        (z.is_finite() && s > 0.0).then_some(z)
    }

    /// Orbits by a screen drag of `delta` points (a full rect width turns by about 180 deg).
    pub fn orbit_by(&mut self, rect: Rect, delta: Vec2) {
        let per_point = std::f64::consts::PI / rect.width().max(1.0) as f64;
        self.yaw_rad -= delta.x as f64 * per_point;
        self.pitch_rad =
            (self.pitch_rad + delta.y as f64 * per_point).clamp(PITCH_MIN_RAD, PITCH_MAX_RAD);
    }

    /// Pans so that the scene follows a screen drag of `delta` points at the target's depth.
    pub fn pan_by(&mut self, rect: Rect, delta: Vec2) {
        let basis = self.basis();
        let metres_per_point = self.distance_m / Self::focal(rect, self.fov_y_rad);
        let shift = add(
            scale(basis.right, -delta.x as f64 * metres_per_point),
            scale(basis.up, delta.y as f64 * metres_per_point),
        );
        self.target_m = add(self.target_m, shift);
    }

    /// Zooms in (`factor` > 1) or out, keeping the target.
    pub fn zoom_by(&mut self, factor: f64) {
        if factor.is_finite() && factor > 0.0 {
            self.distance_m = (self.distance_m / factor).clamp(DISTANCE_MIN_M, DISTANCE_MAX_M);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point at a height projected on the screen is picked back at that height (to 0.1 mm:
    /// the screen position is f32), from the orbit and the side view; the top view sees the
    /// line end-on.
    #[test]
    fn pick_height_inverts_the_projection() {
        let rect = Rect::from_min_size(Pos2::ZERO, egui::vec2(800.0, 600.0));
        for camera in [Camera::orbit(), Camera::side()] {
            for z in [-1.5, -1.2, -0.4] {
                let base = [0.7, -0.3];
                let screen = camera.project(rect, [base[0], base[1], z]).unwrap();
                let picked = camera.pick_height(rect, screen, base).unwrap();
                assert!((picked - z).abs() < 1e-4, "{picked} vs {z}");
            }
        }
        let top = Camera::top();
        let screen = top.project(rect, [0.0, 0.0, -1.5]).unwrap();
        assert!(top.pick_height(rect, screen, [0.0, 0.0]).is_none());
    }

    fn rect() -> Rect {
        Rect::from_min_size(Pos2::new(200.0, 40.0), Vec2::new(800.0, 600.0))
    }

    /// Projecting a ground point and picking at that screen point returns the point: the
    /// round trip is exact up to f32 screen coordinates (1e-6 relative of a few metres of
    /// depth: well below 1 mm).
    #[test]
    fn ground_pick_inverts_projection() {
        for camera in [Camera::orbit(), Camera::side(), Camera::top()] {
            let mut camera = camera;
            if camera.pitch_rad == 0.0 {
                // Level with the target, the ground is seen at a grazing angle: look down a bit.
                camera.pitch_rad = 0.3;
            }
            for p in [[0.0, 0.0], [1.0, -0.5], [-1.2, 0.8], [0.3, 1.1]] {
                let screen = camera
                    .project(rect(), [p[0], p[1], -1.5])
                    .expect("in front of the eye");
                let picked = camera.pick_ground(rect(), screen, -1.5).expect("hits");
                let miss = (picked[0] - p[0]).hypot(picked[1] - p[1]);
                assert!(miss < 1e-3, "{camera:?} {p:?} -> {picked:?}");
            }
        }
    }

    #[test]
    fn target_projects_to_the_centre_and_top_view_has_x_right_y_up() {
        let camera = Camera::top();
        let c = camera.project(rect(), camera.target_m).unwrap();
        assert!((c - rect().center()).length() < 1e-3);
        let east = camera.project(rect(), [1.0, 0.0, -1.5]).unwrap();
        let north = camera.project(rect(), [0.0, 1.0, -1.5]).unwrap();
        assert!(east.x > c.x + 10.0 && (east.y - c.y).abs() < 1e-3);
        assert!(north.y < c.y - 10.0 && (north.x - c.x).abs() < 1e-3);
    }

    #[test]
    fn points_above_the_horizon_do_not_pick_and_behind_do_not_project() {
        let camera = Camera::side();
        // The top edge of a level view looks above the horizon.
        assert!(camera
            .pick_ground(rect(), rect().center_top(), -1.5)
            .is_none());
        let behind = add(camera.eye_m(), sub(camera.eye_m(), camera.target_m));
        assert!(camera.project(rect(), behind).is_none());
        // A segment from behind to in front is clipped, not dropped.
        assert!(camera
            .project_segment(rect(), behind, camera.target_m)
            .is_some());
    }

    #[test]
    fn orbit_zoom_and_pan_move_the_view() {
        let mut camera = Camera::orbit();
        let p = [1.0, 0.5, -1.5];
        let before = camera.project(rect(), p).unwrap();
        camera.orbit_by(rect(), Vec2::new(40.0, 0.0));
        assert!((camera.project(rect(), p).unwrap() - before).length() > 5.0);
        let d = camera.distance_m;
        camera.zoom_by(2.0);
        assert!((camera.distance_m - d / 2.0).abs() < 1e-12);
        // Panning by a drag keeps the target's screen point under the cursor.
        let mut camera = Camera::orbit();
        let at = camera.project(rect(), camera.target_m).unwrap();
        let old_target = camera.target_m;
        camera.pan_by(rect(), Vec2::new(30.0, -20.0));
        let moved = camera.project(rect(), old_target).unwrap();
        assert!((moved - (at + Vec2::new(30.0, -20.0))).length() < 0.5);
        // The pitch stays within straight down.
        camera.orbit_by(rect(), Vec2::new(0.0, 1e4));
        assert!(camera.pitch_rad <= std::f64::consts::FRAC_PI_2);
    }
}
