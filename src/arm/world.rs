//! The world the arm moves in, as data (SPEC §1.4): circular obstacles, half-planes,
//! joint ranges, three destinations with a tolerance radius, and capsule links.
//!
//! This file holds the f64 geometry (the reference); `lanes.rs` has its f32 twin.

use std::f64::consts::PI;
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::{ArmParams, Collision};

/// Number of destinations (and elemental tasks, n in the paper).
pub const DESTINATIONS: usize = 3;

/// A circular obstacle.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Circle {
    /// Centre (x, y), m.
    #[serde(deserialize_with = "exact::pair")]
    pub center: [f64; 2],
    /// Radius, m (positive).
    pub radius: f64,
}

/// A solid half-plane {p : normal · p ≤ offset}, e.g. a floor; `normal` points into free space.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HalfPlane {
    /// Outward normal (normalised on load; must be non-zero).
    #[serde(deserialize_with = "exact::pair")]
    pub normal: [f64; 2],
    /// Offset along the normal, m.
    pub offset: f64,
}

/// The world: what the links may touch and where the destinations are.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// Radius of each link capsule, m. Default 0.02.
    #[serde(default = "defaults::link_radius")]
    pub link_radius: f64,
    /// Arrival tolerance: the end-effector is at a destination within this radius, m. Default 0.06.
    #[serde(default = "defaults::tolerance")]
    pub tolerance: f64,
    /// Open range of θ1, rad; leaving it is a collision of link 1. Default (π/4, 7π/4).
    #[serde(default = "defaults::theta1_range", deserialize_with = "exact::pair")]
    pub theta1_range: [f64; 2],
    /// Open range of θ2, rad; leaving it is a collision of link 2. Default (−3π/4, 3π/4).
    #[serde(default = "defaults::theta2_range", deserialize_with = "exact::pair")]
    pub theta2_range: [f64; 2],
    /// Destinations D1, D2, D3 (x, y), m.
    #[serde(deserialize_with = "exact::destinations")]
    pub destinations: [[f64; 2]; DESTINATIONS],
    /// Circular obstacles.
    #[serde(default)]
    pub circles: Vec<Circle>,
    /// Solid half-planes.
    #[serde(default)]
    pub half_planes: Vec<HalfPlane>,
}

/// Fixed-length arrays read strictly: the TOML reader would otherwise drop extra elements
/// (a fourth destination, a three-element centre) without a word.
mod exact {
    use serde::de::Error;
    use serde::{Deserialize, Deserializer};

    fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        let n = v.len();
        v.try_into().map_err(|_| D::Error::invalid_length(n, &format!("an array of {N} numbers").as_str()))
    }

    pub fn pair<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
        array::<D, 2>(d)
    }

    pub fn destinations<'de, D: Deserializer<'de>>(d: D) -> Result<[[f64; 2]; super::DESTINATIONS], D::Error> {
        let v = Vec::<Vec<f64>>::deserialize(d)?;
        let n = v.len();
        let pairs: Vec<[f64; 2]> = v
            .into_iter()
            .map(|p| {
                let k = p.len();
                p.try_into().map_err(|_| D::Error::invalid_length(k, &"a destination of 2 numbers (x, y)"))
            })
            .collect::<Result<_, _>>()?;
        pairs.try_into().map_err(|_| D::Error::invalid_length(n, &format!("{} destinations", super::DESTINATIONS).as_str()))
    }
}

mod defaults {
    use super::PI;
    pub fn link_radius() -> f64 {
        0.02
    }
    pub fn tolerance() -> f64 {
        0.06
    }
    pub fn theta1_range() -> [f64; 2] {
        [PI / 4.0, 7.0 * PI / 4.0]
    }
    pub fn theta2_range() -> [f64; 2] {
        [-3.0 * PI / 4.0, 3.0 * PI / 4.0]
    }
}

impl Default for World {
    /// The SPEC's default world (also shipped as `cases/world.toml`).
    fn default() -> Self {
        Self {
            link_radius: defaults::link_radius(),
            tolerance: defaults::tolerance(),
            theta1_range: defaults::theta1_range(),
            theta2_range: defaults::theta2_range(),
            destinations: [[-0.55, 0.35], [0.0, 0.75], [0.6, 0.25]],
            circles: vec![Circle { center: [-0.35, 0.75], radius: 0.12 }, Circle { center: [0.45, 0.62], radius: 0.12 }],
            half_planes: Vec::new(),
        }
    }
}

/// A world file that cannot be used: names the file or the field and the value.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    #[error("cannot read world file {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error("world file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("world.{field} is invalid: {message}")]
    Invalid { field: String, message: String },
}

/// `text` with its control characters escaped (a newline as `\n`), so that a message that
/// quotes a caller's value (a path, a parameter) stays on one line.
pub fn one_line(text: &str) -> String {
    text.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

impl World {
    /// Reads a TOML world file and validates it; half-plane normals are normalised.
    pub fn load(path: &Path) -> Result<Self, WorldError> {
        let shown = one_line(&path.display().to_string());
        let text = std::fs::read_to_string(path).map_err(|source| WorldError::Read { path: shown.clone(), source })?;
        Self::from_toml(&text).map_err(|e| match e {
            WorldError::Parse { message, .. } => WorldError::Parse { path: shown, message },
            other => other,
        })
    }

    /// Parses and validates a TOML world description.
    pub fn from_toml(text: &str) -> Result<Self, WorldError> {
        let mut world: World = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
            let message = e.message().replace('\n', " ");
            WorldError::Parse {
                path: "<string>".into(),
                message: match line {
                    Some(line) => format!("line {line}: {message}"),
                    None => message,
                },
            }
        })?;
        world.validate()?;
        for hp in &mut world.half_planes {
            let norm = hp.normal[0].hypot(hp.normal[1]);
            hp.normal = [hp.normal[0] / norm, hp.normal[1] / norm];
            hp.offset /= norm;
        }
        Ok(world)
    }

    /// Checks every number: finite, positive radii, ordered ranges, a free shoulder.
    pub fn validate(&self) -> Result<(), WorldError> {
        let invalid = |field: String, message: String| Err(WorldError::Invalid { field, message });
        let finite = |field: &str, values: &[f64]| -> Result<(), WorldError> {
            match values.iter().find(|v| !v.is_finite()) {
                Some(v) => invalid(field.into(), format!("{v} is not finite")),
                None => Ok(()),
            }
        };
        finite("link_radius", &[self.link_radius])?;
        finite("tolerance", &[self.tolerance])?;
        finite("theta1_range", &self.theta1_range)?;
        finite("theta2_range", &self.theta2_range)?;
        if self.link_radius < 0.0 {
            return invalid("link_radius".into(), format!("{} is negative", self.link_radius));
        }
        if self.tolerance <= 0.0 {
            return invalid("tolerance".into(), format!("{} is not positive", self.tolerance));
        }
        for (name, [lo, hi]) in [("theta1_range", self.theta1_range), ("theta2_range", self.theta2_range)] {
            if lo >= hi {
                return invalid(name.into(), format!("[{lo}, {hi}] is empty"));
            }
        }
        for (k, d) in self.destinations.iter().enumerate() {
            finite(&format!("destinations[{k}]"), d)?;
        }
        for (k, c) in self.circles.iter().enumerate() {
            let field = format!("circles[{k}]");
            finite(&field, &[c.center[0], c.center[1], c.radius])?;
            if c.radius <= 0.0 {
                return invalid(field, format!("radius {} is not positive", c.radius));
            }
            if c.center[0].hypot(c.center[1]) <= c.radius + self.link_radius {
                return invalid(field, "the shoulder (origin) lies inside it".into());
            }
        }
        for (k, hp) in self.half_planes.iter().enumerate() {
            let field = format!("half_planes[{k}]");
            finite(&field, &[hp.normal[0], hp.normal[1], hp.offset])?;
            let norm = hp.normal[0].hypot(hp.normal[1]);
            if norm == 0.0 {
                return invalid(field, "normal is zero".into());
            }
            if 0.0 <= hp.offset / norm + self.link_radius {
                return invalid(field, "the shoulder (origin) lies inside it".into());
            }
        }
        Ok(())
    }

    /// Which links collide in configuration (θ1, θ2), or `None`. Joint 1 out of its range
    /// counts as link 1, joint 2 as link 2 (SPEC §1.4); touching counts as a collision.
    pub fn collision(&self, arm: &ArmParams, th1: f64, th2: f64) -> Option<Collision> {
        let (p1, p2) = forward_kinematics(arm, th1, th2);
        let mut link1 = th1 <= self.theta1_range[0] || th1 >= self.theta1_range[1];
        let mut link2 = th2 <= self.theta2_range[0] || th2 >= self.theta2_range[1];
        link1 |= self.capsule_hits(&[0.0, 0.0], &p1);
        link2 |= self.capsule_hits(&p1, &p2);
        Collision::from_links(link1, link2)
    }

    /// Whether the capsule around segment a–b touches an obstacle.
    pub fn capsule_hits(&self, a: &[f64; 2], b: &[f64; 2]) -> bool {
        let r = self.link_radius;
        let circle = self.circles.iter().any(|c| {
            let reach = c.radius + r;
            segment_point_distance_sq(a, b, &c.center) <= reach * reach
        });
        let plane = self.half_planes.iter().any(|hp| {
            let depth = |p: &[f64; 2]| hp.normal[0] * p[0] + hp.normal[1] * p[1] - hp.offset;
            depth(a).min(depth(b)) <= r
        });
        circle || plane
    }

    /// The first destination in `mask` (bit k for destination k) that the end-effector
    /// p2 is within the tolerance of, or `None`.
    pub fn arrival(&self, p2: &[f64; 2], mask: u8) -> Option<u8> {
        let tol2 = self.tolerance * self.tolerance;
        (0..DESTINATIONS as u8).find(|&k| {
            let d = self.destinations[k as usize];
            mask & (1 << k) != 0 && (p2[0] - d[0]).powi(2) + (p2[1] - d[1]).powi(2) <= tol2
        })
    }

    /// The inverse-kinematic solutions (θ1, θ2) that put the end-effector exactly at
    /// `target`, inside the joint ranges and free of collisions (0, 1 or 2 of them).
    pub fn free_ik_solutions(&self, arm: &ArmParams, target: [f64; 2]) -> Vec<[f64; 2]> {
        inverse_kinematics(arm, target)
            .into_iter()
            .filter_map(|[th1, th2]| {
                // θ1 is defined modulo 2π; pick the representative inside the range if any.
                let lo = self.theta1_range[0];
                let th1 = lo + (th1 - lo).rem_euclid(2.0 * PI);
                self.collision(arm, th1, th2).is_none().then_some([th1, th2])
            })
            .collect()
    }
}

/// Elbow p1 and end-effector p2 at (θ1, θ2) (SPEC §1.1).
pub fn forward_kinematics(arm: &ArmParams, th1: f64, th2: f64) -> ([f64; 2], [f64; 2]) {
    let p1 = [arm.l1 * th1.sin(), -arm.l1 * th1.cos()];
    let p2 = [p1[0] + arm.l2 * (th1 + th2).sin(), p1[1] - arm.l2 * (th1 + th2).cos()];
    (p1, p2)
}

/// Both closed-form inverse-kinematic solutions (elbow one way, then the other), with θ1
/// in [0, 2π); empty when the target is out of reach. Joint ranges are not applied.
pub fn inverse_kinematics(arm: &ArmParams, target: [f64; 2]) -> Vec<[f64; 2]> {
    let [x, y] = target;
    let r2 = x * x + y * y;
    let c2 = (r2 - arm.l1 * arm.l1 - arm.l2 * arm.l2) / (2.0 * arm.l1 * arm.l2);
    if !(-1.0..=1.0).contains(&c2) {
        return Vec::new();
    }
    // Angle of the target measured from the downward vertical, counter-clockwise.
    let phi = x.atan2(-y);
    [1.0, -1.0]
        .iter()
        .map(|sign| {
            let th2 = sign * c2.acos();
            let th1 = phi - (arm.l2 * th2.sin()).atan2(arm.l1 + arm.l2 * th2.cos());
            [th1.rem_euclid(2.0 * PI), th2]
        })
        .collect()
}

/// Squared distance from point c to segment a–b.
pub fn segment_point_distance_sq(a: &[f64; 2], b: &[f64; 2], c: &[f64; 2]) -> f64 {
    let v = [b[0] - a[0], b[1] - a[1]];
    let w = [c[0] - a[0], c[1] - a[1]];
    let len2 = v[0] * v[0] + v[1] * v[1];
    let t = if len2 > 0.0 { ((w[0] * v[0] + w[1] * v[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let d = [a[0] + t * v[0] - c[0], a[1] + t * v[1] - c[1]];
    d[0] * d[0] + d[1] * d[1]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_kinematics_round_trips_through_forward_kinematics() {
        let arm = ArmParams::default();
        for target in [[-0.55, 0.35], [0.0, 0.75], [0.6, 0.25], [0.3, -0.2], [0.99, 0.0]] {
            let sols = inverse_kinematics(&arm, target);
            assert_eq!(sols.len(), 2);
            for [th1, th2] in sols {
                let (_, p2) = forward_kinematics(&arm, th1, th2);
                assert!((p2[0] - target[0]).abs() < 1e-12 && (p2[1] - target[1]).abs() < 1e-12);
            }
        }
        assert!(inverse_kinematics(&arm, [1.2, 0.0]).is_empty());
    }

    #[test]
    fn segment_distance_covers_interior_and_endpoints() {
        let (a, b) = ([0.0, 0.0], [1.0, 0.0]);
        assert!((segment_point_distance_sq(&a, &b, &[0.5, 0.3]) - 0.09).abs() < 1e-15);
        assert!((segment_point_distance_sq(&a, &b, &[-0.3, 0.4]) - 0.25).abs() < 1e-15);
        assert!((segment_point_distance_sq(&a, &b, &[1.3, -0.4]) - 0.25).abs() < 1e-15);
    }

    #[test]
    fn default_world_equals_the_shipped_example_file() {
        let text = include_str!("../../cases/world.toml");
        assert_eq!(World::from_toml(text).unwrap(), World::default());
    }

    #[test]
    fn bad_worlds_name_the_field() {
        let err = |t: &str| World::from_toml(t).unwrap_err().to_string();
        let d = "destinations = [[-0.55, 0.35], [0.0, 0.75], [0.6, 0.25]]\n";
        assert!(err(&format!("{d}tolerance = -1.0")).contains("world.tolerance"));
        assert!(err(&format!("{d}[[circles]]\ncenter = [0.0, 0.05]\nradius = 0.1")).contains("circles[0]"));
        assert!(err(&format!("{d}[[circles]]\ncenter = [0.5, 0.5]\nradius = 0.0")).contains("radius"));
        assert!(err(&format!("{d}[[half_planes]]\nnormal = [0.0, 0.0]\noffset = -1.0")).contains("normal is zero"));
        assert!(err(&format!("{d}theta2_range = [1.0, -1.0]")).contains("theta2_range"));
        assert!(err(&format!("{d}colour = 3")).contains("unknown field"));
        assert!(
            err("destinations = [[0.0, 0.5]]").contains("line 1: invalid length 1, expected 3 destinations"),
            "{}",
            err("destinations = [[0.0, 0.5]]")
        );
        // Extra elements are refused, not dropped.
        assert!(err("destinations = [[-0.55, 0.35], [0.0, 0.75], [0.6, 0.25], [0.1, 0.1]]").contains("expected 3 destinations"));
        assert!(err("destinations = [[-0.55, 0.35, 1.0], [0.0, 0.75], [0.6, 0.25]]").contains("a destination of 2 numbers"));
        assert!(err(&format!("{d}[[circles]]\ncenter = [0.4, 0.5, 0.1]\nradius = 0.1")).contains("an array of 2 numbers"));
        assert!(err(&format!("{d}theta1_range = [1.0, 2.0, 3.0]")).contains("an array of 2 numbers"));
    }
}
