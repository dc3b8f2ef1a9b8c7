//! Targets as geometry: a point at any height, an open box, walls to clear, a target that
//! moves. What the arm must get right is the release state; everything after it is exact
//! ballistics, so each target is judged on the flight from a release state:
//!
//! - every target has a **hit point** h (x, y) that the throw must bring onto the target's
//!   **goal** g: the miss is ‖h - g‖. For a point (x, y, z), h is where the object comes down
//!   through the height z; for a box, the midpoint of where it comes down through the rim's
//!   height and the floor's (centring that segment in the opening gives the widest clearance
//!   on every side); for a moving target, where the target must have been at the start of the
//!   throw for the landing to meet it (the landing less its velocity times the time from the
//!   start of the run-up to the landing);
//! - constraints are **clearances** in metres, positive when met: a box's rim and floor
//!   crossings inside its walls, the flight above each wall it passes.
//!
//! The geometry is written once over [`Dual`] numbers (value and derivatives with respect to
//! six parameters), so the solver gets exact gradients through the release model's Jacobian,
//! and plain values come from the same code with no derivatives.
//!
//! On the command line (and wherever a target is written down) a target is spelled as its
//! flag's value: `x,y` (the ground), `x,y,z`, a box `x,y,z,width,depth,wall_height`, a wall
//! `x1,y1,x2,y2,height`, a moving target `x,y,vx,vy`; see [`Target::parse_point`] and the
//! other parsers.

use crate::error::{Error, Result};
use crate::throw::{ReleaseState, ThrowOutcome};
use serde::Serialize;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number with its derivatives with respect to six parameters (forward-mode automatic
/// differentiation): enough to carry d/dtau through the flight geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual {
    pub value: f64,
    pub derivative: [f64; 6],
}

impl Dual {
    /// A constant (no derivatives).
    pub fn constant(value: f64) -> Dual {
        Dual {
            value,
            derivative: [0.0; 6],
        }
    }

    pub fn sqrt(self) -> Dual {
        let root = self.value.sqrt();
        let scale = 0.5 / root;
        Dual {
            value: root,
            derivative: self.derivative.map(|d| d * scale),
        }
    }

    pub fn abs(self) -> Dual {
        if self.value < 0.0 {
            -self
        } else {
            self
        }
    }

    /// The smaller of the two (the derivative of the one taken).
    pub fn min(self, other: Dual) -> Dual {
        if other.value < self.value {
            other
        } else {
            self
        }
    }
}

impl From<f64> for Dual {
    fn from(value: f64) -> Dual {
        Dual::constant(value)
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        Dual {
            value: self.value + o.value,
            derivative: std::array::from_fn(|k| self.derivative[k] + o.derivative[k]),
        }
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        Dual {
            value: self.value - o.value,
            derivative: std::array::from_fn(|k| self.derivative[k] - o.derivative[k]),
        }
    }
}

impl Mul for Dual {
    type Output = Dual;
    // The product rule: (uv)' = u'v + uv'.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Dual) -> Dual {
        Dual {
            value: self.value * o.value,
            derivative: std::array::from_fn(|k| {
                self.derivative[k] * o.value + self.value * o.derivative[k]
            }),
        }
    }
}

impl Div for Dual {
    type Output = Dual;
    // The quotient rule: (u/v)' = (u' - (u/v) v') / v.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Dual) -> Dual {
        let inverse = 1.0 / o.value;
        Dual {
            value: self.value * inverse,
            derivative: std::array::from_fn(|k| {
                (self.derivative[k] - self.value * inverse * o.derivative[k]) * inverse
            }),
        }
    }
}

impl Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, c: f64) -> Dual {
        Dual {
            value: self.value * c,
            derivative: self.derivative.map(|d| d * c),
        }
    }
}

impl Add<f64> for Dual {
    type Output = Dual;
    fn add(self, c: f64) -> Dual {
        Dual {
            value: self.value + c,
            ..self
        }
    }
}

impl Sub<f64> for Dual {
    type Output = Dual;
    fn sub(self, c: f64) -> Dual {
        self + (-c)
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        self * -1.0
    }
}

/// The release state as duals: position x, y, z, then velocity vx, vy, vz.
pub type DualState = [Dual; 6];

/// A release state with no derivatives.
pub fn constant_state(release: &ReleaseState) -> DualState {
    let [x, y, z] = release.position_m;
    let [vx, vy, vz] = release.velocity_m_s;
    [x, y, z, vx, vy, vz].map(Dual::constant)
}

/// The flight's world: gravity along -z, the ground plane, and the release time (from the
/// start of the run-up) that moving targets count from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flight {
    pub gravity_m_s2: f64,
    pub ground_z_m: f64,
    pub release_time_s: f64,
}

/// Where the flight from `s` comes down through the height `z_m`: (x, y, time after the
/// release), or `None` when it never gets that high. The descending root of
/// z0 + vz t - g t^2 / 2 = z: t = (vz + sqrt(vz^2 + 2 g (z0 - z))) / g.
pub fn descent_through(s: &DualState, gravity_m_s2: f64, z_m: f64) -> Option<[Dual; 3]> {
    let [x0, y0, z0, vx, vy, vz] = *s;
    let discriminant = vz * vz + (z0 - z_m) * (2.0 * gravity_m_s2);
    if discriminant.value.is_nan() || discriminant.value < 0.0 {
        return None;
    }
    let t = (vz + discriminant.sqrt()) * (1.0 / gravity_m_s2);
    Some([x0 + vx * t, y0 + vy * t, t])
}

/// The highest point of the flight from `s`, in z.
pub fn apex_z(release: &ReleaseState, gravity_m_s2: f64) -> f64 {
    let vz = release.velocity_m_s[2];
    release.position_m[2] + vz.max(0.0).powi(2) / (2.0 * gravity_m_s2)
}

/// An open box standing with its floor at `floor_m` (its centre x, y, z): `width_m` along x,
/// `depth_m` along y, walls `wall_height_m` high; the object enters through the top.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OpenBox {
    pub floor_m: [f64; 3],
    pub width_m: f64,
    pub depth_m: f64,
    pub wall_height_m: f64,
}

impl OpenBox {
    /// The height of the rim.
    pub fn rim_z_m(&self) -> f64 {
        self.floor_m[2] + self.wall_height_m
    }

    /// How far inside the walls the point (x, y) is: the smaller of the distances to the
    /// nearest side along x and along y (negative outside).
    fn inside_by(&self, x: Dual, y: Dual) -> Dual {
        let along_x = Dual::constant(0.5 * self.width_m) - (x - self.floor_m[0]).abs();
        let along_y = Dual::constant(0.5 * self.depth_m) - (y - self.floor_m[1]).abs();
        along_x.min(along_y)
    }
}

/// A wall standing on the ground from `from` to `to` (x, y), `height_m` above the ground: the
/// flight must pass above it (or around its ends).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Wall {
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub height_m: f64,
}

impl Wall {
    /// How high above the wall's top the flight from `s` passes, if its path over the ground
    /// (a straight line from the release to the arrival at `arrival_t`) crosses the wall.
    fn clearance(&self, s: &DualState, flight: &Flight, arrival_t: Dual) -> Option<Dual> {
        let [x0, y0, z0, vx, vy, vz] = *s;
        let [ax, ay] = self.from;
        let (ex, ey) = (self.to[0] - ax, self.to[1] - ay);
        // The normal of the wall's line, and the path's signed distance from it over time.
        let (nx, ny) = (-ey, ex);
        let offset = (x0 - ax) * nx + (y0 - ay) * ny;
        let rate = vx * nx + vy * ny;
        if rate.value == 0.0 {
            return None;
        }
        let t = -offset / rate;
        if !(t.value > 0.0 && t.value < arrival_t.value) {
            return None;
        }
        let (px, py) = (x0 + vx * t, y0 + vy * t);
        let along = ((px - ax) * ex + (py - ay) * ey) * (1.0 / (ex * ex + ey * ey));
        if !(0.0..=1.0).contains(&along.value) {
            return None;
        }
        let z = z0 + vz * t - t * t * (0.5 * flight.gravity_m_s2);
        Some(z - (flight.ground_z_m + self.height_m))
    }
}

/// What the throw is aimed at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Target {
    /// A point on the ground plane (the paper's goals).
    Ground([f64; 2]),
    /// A point at any height: the object comes down through z at (x, y).
    Point([f64; 3]),
    /// An open box to drop into.
    Box(OpenBox),
    /// A target on the ground at `start_m` when the run-up begins, moving at `velocity_m_s`:
    /// hit where it is when the object lands.
    Moving {
        start_m: [f64; 2],
        velocity_m_s: [f64; 2],
    },
}

/// How the flight from a release state meets a target: its hit point against the goal, and
/// the clearances of the constraints (positive when met).
#[derive(Debug, Clone, PartialEq)]
pub struct Meeting {
    /// The hit point (see the module documentation) minus the goal.
    pub miss: [Dual; 2],
    /// The box's rim crossing inside its walls by, then the floor crossing (boxes only).
    pub box_clearance: Option<[Dual; 2]>,
    /// Per wall, how high above it the flight passes (`None`: it does not pass over it).
    pub wall_clearance: Vec<Option<Dual>>,
    /// Where the object comes down through the target's height, and when after the release.
    pub arrival: [Dual; 3],
}

impl Meeting {
    /// The miss in metres.
    pub fn miss_m(&self) -> f64 {
        self.miss[0].value.hypot(self.miss[1].value)
    }

    /// The smallest clearance of the constraints, in metres (`None`: no constraint applies).
    pub fn clearance_m(&self) -> Option<f64> {
        self.clearances().map(|c| c.value).reduce(f64::min)
    }

    /// Every clearance that applies.
    pub fn clearances(&self) -> impl Iterator<Item = Dual> + '_ {
        self.box_clearance
            .iter()
            .flatten()
            .copied()
            .chain(self.wall_clearance.iter().flatten().copied())
    }
}

impl Target {
    /// The goal the hit point is brought onto: the point's or box's (x, y), the moving target's
    /// start.
    pub fn goal(&self) -> [f64; 2] {
        match *self {
            Target::Ground(p) => p,
            Target::Point([x, y, _]) => [x, y],
            Target::Box(b) => [b.floor_m[0], b.floor_m[1]],
            Target::Moving { start_m, .. } => start_m,
        }
    }

    /// The height the object must come down through (the floor, for a box).
    pub fn height_m(&self, ground_z_m: f64) -> f64 {
        match *self {
            Target::Ground(_) | Target::Moving { .. } => ground_z_m,
            Target::Point([.., z]) => z,
            Target::Box(b) => b.floor_m[2],
        }
    }

    /// Where a moving target is `since_start_s` after the run-up began (`None` for the others).
    pub fn moving_at(&self, since_start_s: f64) -> Option<[f64; 2]> {
        match *self {
            Target::Moving {
                start_m,
                velocity_m_s,
            } => Some([
                start_m[0] + velocity_m_s[0] * since_start_s,
                start_m[1] + velocity_m_s[1] * since_start_s,
            ]),
            _ => None,
        }
    }

    /// A short name of the kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Target::Ground(_) => "ground",
            Target::Point(_) => "point",
            Target::Box(_) => "box",
            Target::Moving { .. } => "moving",
        }
    }

    /// How the flight from `s` meets this target with `walls` standing, or `None` when it
    /// never comes down through the target's height (or the box's rim).
    pub fn meet(&self, s: &DualState, flight: &Flight, walls: &[Wall]) -> Option<Meeting> {
        let height = self.height_m(flight.ground_z_m);
        let arrival = descent_through(s, flight.gravity_m_s2, height)?;
        let [x, y, t] = arrival;
        let goal = self.goal();
        let (miss, box_clearance) = match *self {
            Target::Ground(_) | Target::Point(_) => ([x - goal[0], y - goal[1]], None),
            Target::Box(b) => {
                let [rx, ry, _] = descent_through(s, flight.gravity_m_s2, b.rim_z_m())?;
                let middle = [(rx + x) * 0.5, (ry + y) * 0.5];
                (
                    [middle[0] - goal[0], middle[1] - goal[1]],
                    Some([b.inside_by(rx, ry), b.inside_by(x, y)]),
                )
            }
            Target::Moving { velocity_m_s, .. } => {
                let since_start = t + flight.release_time_s;
                (
                    [
                        x - since_start * velocity_m_s[0] - goal[0],
                        y - since_start * velocity_m_s[1] - goal[1],
                    ],
                    None,
                )
            }
        };
        // The flight ends at the target: walls are checked up to the arrival.
        let wall_clearance = walls.iter().map(|w| w.clearance(s, flight, t)).collect();
        Some(Meeting {
            miss,
            box_clearance,
            wall_clearance,
            arrival,
        })
    }

    /// Parses `x,y` (the ground) or `x,y,z` for the flag or field `name`.
    pub fn parse_point(name: &str, text: &str) -> Result<Target> {
        match numbers(name, text, &[2, 3], "x,y or x,y,z")?[..] {
            [x, y] => Ok(Target::Ground([x, y])),
            [x, y, z] => Ok(Target::Point([x, y, z])),
            _ => unreachable!("two or three numbers"),
        }
    }

    /// Parses `x,y,z,width,depth,wall_height` (sizes positive).
    pub fn parse_box(name: &str, text: &str) -> Result<Target> {
        let v = numbers(name, text, &[6], "x,y,z,width,depth,wall_height")?;
        if v[3..].iter().any(|&s| s <= 0.0) {
            return Err(Error::invalid(
                name,
                format!("\"{text}\": width, depth and wall height must be positive"),
            ));
        }
        Ok(Target::Box(OpenBox {
            floor_m: [v[0], v[1], v[2]],
            width_m: v[3],
            depth_m: v[4],
            wall_height_m: v[5],
        }))
    }

    /// Parses `x,y,vx,vy`.
    pub fn parse_moving(name: &str, text: &str) -> Result<Target> {
        let v = numbers(name, text, &[4], "x,y,vx,vy")?;
        Ok(Target::Moving {
            start_m: [v[0], v[1]],
            velocity_m_s: [v[2], v[3]],
        })
    }
}

impl Wall {
    /// Whether the wall stands between the ground points `a` and `b` (the segment from one to
    /// the other crosses it).
    pub fn separates(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let side = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
            (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
        };
        let (c, d) = (self.from, self.to);
        side(a, b, c) * side(a, b, d) < 0.0 && side(c, d, a) * side(c, d, b) < 0.0
    }

    /// Parses `x1,y1,x2,y2,height` (two distinct ends, height positive).
    pub fn parse(name: &str, text: &str) -> Result<Wall> {
        let v = numbers(name, text, &[5], "x1,y1,x2,y2,height")?;
        if v[4] <= 0.0 {
            return Err(Error::invalid(
                name,
                format!("\"{text}\": the height must be positive"),
            ));
        }
        if v[0] == v[2] && v[1] == v[3] {
            return Err(Error::invalid(
                name,
                format!("\"{text}\": the two ends are the same point"),
            ));
        }
        Ok(Wall {
            from: [v[0], v[1]],
            to: [v[2], v[3]],
            height_m: v[4],
        })
    }
}

/// The comma-separated finite numbers of `text`, as many as one of `counts`.
fn numbers(name: &str, text: &str, counts: &[usize], form: &str) -> Result<Vec<f64>> {
    let values: Vec<f64> = text
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::invalid(
                        name,
                        format!(
                            "'{}' is not a finite number (expected {form}, got '{text}')",
                            v.trim()
                        ),
                    )
                })
        })
        .collect::<Result<_>>()?;
    if !counts.contains(&values.len()) {
        return Err(Error::invalid(
            name,
            format!("expected {form}, got '{text}' ({} numbers)", values.len()),
        ));
    }
    Ok(values)
}

/// How a throw met its target, in plain numbers, for reports and JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetReport {
    pub kind: &'static str,
    /// The hit point's miss of the goal, in mm.
    pub miss_mm: f64,
    /// Where the object came down through the target's height.
    pub arrival_m: [f64; 3],
    /// Seconds from the release to that arrival.
    pub flight_s: f64,
    /// The box's rim and floor crossings inside its walls by (mm), when a box.
    pub box_clearance_mm: Option<[f64; 2]>,
    /// Per wall, how high above it the flight passed (mm), `None` when it did not pass it.
    pub wall_clearance_mm: Vec<Option<f64>>,
    /// Where a moving target was when the object came down.
    pub target_at_arrival_m: Option<[f64; 2]>,
    /// Whether every constraint is met (box entered and landed in, walls cleared).
    pub clear: bool,
}

impl TargetReport {
    /// The report of the throw `outcome` at `target` with `walls`; `None` when the flight never
    /// comes down through the target's height.
    pub fn of(
        target: &Target,
        walls: &[Wall],
        outcome: &ThrowOutcome,
        flight: &Flight,
    ) -> Option<TargetReport> {
        let meeting = target.meet(&constant_state(&outcome.release), flight, walls)?;
        let [x, y, t] = meeting.arrival.map(|d| d.value);
        let target_at_arrival_m = target.moving_at(t + flight.release_time_s);
        Some(TargetReport {
            kind: target.kind(),
            miss_mm: 1e3 * meeting.miss_m(),
            arrival_m: [x, y, target.height_m(flight.ground_z_m)],
            flight_s: t,
            box_clearance_mm: meeting.box_clearance.map(|c| c.map(|d| 1e3 * d.value)),
            wall_clearance_mm: meeting
                .wall_clearance
                .iter()
                .map(|c| c.map(|d| 1e3 * d.value))
                .collect(),
            target_at_arrival_m,
            clear: meeting.clearance_m().is_none_or(|c| c > 0.0),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(p: [f64; 3], v: [f64; 3]) -> DualState {
        constant_state(&ReleaseState {
            time_s: 0.0,
            position_m: p,
            velocity_m_s: v,
        })
    }

    const FLIGHT: Flight = Flight {
        gravity_m_s2: 9.81,
        ground_z_m: -1.5,
        release_time_s: 0.1,
    };

    /// A throw from (0, 0, 0) at 2 m/s along x, 1 m/s up: z(t) = t - 4.905 t^2.
    #[test]
    fn descent_through_a_height_is_the_falling_root() {
        let s = state([0.0, 0.0, 0.0], [2.0, 0.0, 1.0]);
        let [x, _, t] = descent_through(&s, 9.81, -0.5).unwrap();
        // 4.905 t^2 - t - 0.5 = 0.
        let expected = (1.0 + (1.0f64 + 4.0 * 4.905 * 0.5).sqrt()) / (2.0 * 4.905);
        assert!((t.value - expected).abs() < 1e-14);
        assert!((x.value - 2.0 * expected).abs() < 1e-14);
        // Apex at 1 / (2 g) = 0.051 m: nothing comes down through 0.06.
        assert!(descent_through(&s, 9.81, 0.06).is_none());
        assert!(
            (apex_z(
                &ReleaseState {
                    time_s: 0.0,
                    position_m: [0.0; 3],
                    velocity_m_s: [2.0, 0.0, 1.0]
                },
                9.81
            ) - 1.0 / (2.0 * 9.81))
                .abs()
                < 1e-15
        );
    }

    /// The duals' derivatives of the arrival agree with central differences to 1e-7.
    #[test]
    fn derivatives_match_finite_differences() {
        let base = [0.1, -0.2, -0.9, 2.0, 0.5, 0.8];
        let target = Target::Box(OpenBox {
            floor_m: [1.0, 0.3, -1.4],
            width_m: 0.14,
            depth_m: 0.14,
            wall_height_m: 0.1,
        });
        let walls = [Wall {
            from: [0.5, -1.0],
            to: [0.5, 1.0],
            height_m: 0.3,
        }];
        let seeded: DualState = std::array::from_fn(|k| Dual {
            value: base[k],
            derivative: std::array::from_fn(|j| if j == k { 1.0 } else { 0.0 }),
        });
        let meeting = target.meet(&seeded, &FLIGHT, &walls).unwrap();
        let value = |s: [f64; 6]| {
            let m = target
                .meet(&s.map(Dual::constant), &FLIGHT, &walls)
                .unwrap();
            [
                m.miss[0].value,
                m.miss[1].value,
                m.wall_clearance[0].unwrap().value,
            ]
        };
        let h = 1e-6;
        for k in 0..6 {
            let (mut up, mut down) = (base, base);
            up[k] += h;
            down[k] -= h;
            let (a, b) = (value(up), value(down));
            let analytic = [
                meeting.miss[0].derivative[k],
                meeting.miss[1].derivative[k],
                meeting.wall_clearance[0].unwrap().derivative[k],
            ];
            for i in 0..3 {
                let numeric = (a[i] - b[i]) / (2.0 * h);
                assert!(
                    (numeric - analytic[i]).abs() < 1e-7,
                    "d{i}/ds{k}: {numeric} vs {analytic:?}"
                );
            }
        }
    }

    /// A wall is passed above by exactly the flight's height over its top where it crosses.
    #[test]
    fn wall_clearance_is_the_height_over_the_top() {
        let s = state([0.0, 0.0, -1.0], [2.0, 0.0, 0.0]);
        let wall = Wall {
            from: [0.4, -1.0],
            to: [0.4, 1.0],
            height_m: 0.2,
        };
        let meeting = Target::Ground([0.6, 0.0])
            .meet(&s, &FLIGHT, &[wall])
            .unwrap();
        // At x = 0.4, t = 0.2 s: z = -1 - 4.905 * 0.04; the top is at -1.3.
        let expected = -1.0 - 0.5 * 9.81 * 0.04 - (-1.3);
        assert!((meeting.wall_clearance[0].unwrap().value - expected).abs() < 1e-12);
        // A wall beyond the landing, or beside the path, is not passed.
        let far = Wall {
            from: [3.0, -1.0],
            to: [3.0, 1.0],
            height_m: 0.2,
        };
        let beside = Wall {
            from: [0.4, 0.5],
            to: [0.4, 1.0],
            height_m: 0.2,
        };
        let meeting = Target::Ground([0.6, 0.0])
            .meet(&s, &FLIGHT, &[far, beside])
            .unwrap();
        assert_eq!(meeting.wall_clearance, vec![None, None]);
    }

    /// A moving target's hit point is the landing less the target's travel since the start.
    #[test]
    fn moving_target_is_met_where_it_is_at_the_landing() {
        let s = state([0.0, 0.0, -1.0], [2.0, 0.0, 0.0]);
        // Falls 0.5 m: t = sqrt(1 / 9.81).
        let t = (1.0f64 / 9.81).sqrt();
        let target = Target::Moving {
            start_m: [2.0 * t - 0.5 * (t + 0.1), 0.0],
            velocity_m_s: [0.5, 0.0],
        };
        let meeting = target.meet(&s, &FLIGHT, &[]).unwrap();
        assert!(meeting.miss_m() < 1e-12, "{}", meeting.miss_m());
    }

    #[test]
    fn spellings_parse_and_bad_ones_name_the_flag() {
        assert_eq!(
            Target::parse_point("--target", "0.8,-0.3").unwrap(),
            Target::Ground([0.8, -0.3])
        );
        assert_eq!(
            Target::parse_point("--target", "0.8,-0.3,-1.2").unwrap(),
            Target::Point([0.8, -0.3, -1.2])
        );
        for (text, parse) in [
            (
                "1,2,3,4",
                Target::parse_point as fn(&str, &str) -> Result<Target>,
            ),
            ("1,2,x", Target::parse_point),
            ("1,2,3,0.1,0.1,0", Target::parse_box),
            ("1,2,3", Target::parse_moving),
        ] {
            let e = parse("--flag", text).unwrap_err().to_string();
            assert!(e.starts_with("--flag: "), "{e}");
        }
        assert!(Wall::parse("--wall", "0,0,0,0,1").is_err());
        assert!(Wall::parse("--wall", "0,0,1,0,-1").is_err());
    }
}
