//! What can be known about a world and an arm before any training (the `world` command and
//! the checks every training runs first): each destination's collision-free inverse-kinematic
//! solutions, how many straight joint-space paths the obstacles block, how much of the joint
//! space is a free start, and whether the servo and the integrator are stable at each
//! destination (the eigenvalues of the linearised closed loop, through `faer`).

use faer::Mat;

use super::reference::{derivative, State};
use super::sampler::{self, NoFreeStart};
use super::world::{forward_kinematics, DESTINATIONS};
use super::{ArmParams, World};
use crate::rng::{stream, uniform};

/// RK4's stability limit on the negative real axis: |R(z)| ≤ 1 for z ∈ [−2.785…, 0].
pub const RK4_REAL_AXIS_LIMIT: f64 = 2.785_293_563_405_282;

/// |R(z)| of classical RK4, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24: the factor by which one
/// substep multiplies a linear mode e^{λt} with z = hλ. Below 1 the integration is stable.
pub fn rk4_amplification(re: f64, im: f64) -> f64 {
    // Horner in complex arithmetic: 1 + z(1 + z/2 (1 + z/3 (1 + z/4))).
    let mul = |(a, b): (f64, f64), (c, d): (f64, f64)| (a * c - b * d, a * d + b * c);
    let mut acc = (1.0, 0.0);
    for k in [4.0, 3.0, 2.0, 1.0] {
        let t = mul(acc, (re / k, im / k));
        acc = (1.0 + t.0, t.1);
    }
    acc.0.hypot(acc.1)
}

/// The linearised closed loop of the arm held at a pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Stability {
    /// The pose (θ1, θ2), rad.
    pub pose: [f64; 2],
    /// The set-point offset θ_ref − θ that holds the pose against gravity, K1⁻¹ G(θ), rad:
    /// how far a zero command lets the arm sag.
    pub sag: [f64; 2],
    /// Eigenvalues (re, im) of ∂ż/∂z at the pose at rest with the holding set-point, 1/s.
    pub eigenvalues: Vec<(f64, f64)>,
    /// h·max|λ| for the RK4 substep h (compare with [`RK4_REAL_AXIS_LIMIT`]).
    pub h_lambda_max: f64,
    /// The largest |R(hλ)| over the eigenvalues: stable below 1.
    pub rk4_amplification: f64,
}

impl Stability {
    pub fn stable(&self) -> bool {
        self.rk4_amplification <= 1.0 && self.eigenvalues.iter().all(|e| e.0 < 0.0)
    }
}

/// The closed-loop linearisation at `pose`: the servo set-point is the one that holds the pose
/// at rest (θ_ref = θ + K1⁻¹ G(θ)), so the pose is an equilibrium, and the Jacobian of the
/// reference derivative there is taken by central differences (it then includes every term of
/// SPEC §1.2 whatever the parameters).
pub fn closed_loop_stability(arm: &ArmParams, pose: [f64; 2]) -> Stability {
    let [th1, th2] = pose;
    let s12 = (th1 + th2).sin();
    let gravity =
        [(arm.m1 * arm.lc1 + arm.m2 * arm.l1) * arm.g * th1.sin() + arm.m2 * arm.lc2 * arm.g * s12, arm.m2 * arm.lc2 * arm.g * s12];
    let sag = [gravity[0] / arm.k1[0], gravity[1] / arm.k1[1]];
    let th_ref = [th1 + sag[0], th2 + sag[1]];
    let at: State = [th1, 0.0, th2, 0.0];
    let eps = 1e-6;
    let jacobian = Mat::<f64>::from_fn(4, 4, |i, j| {
        let (mut up, mut down) = (at, at);
        up[j] += eps;
        down[j] -= eps;
        (derivative(arm, &up, th_ref)[i] - derivative(arm, &down, th_ref)[i]) / (2.0 * eps)
    });
    let eigenvalues: Vec<(f64, f64)> = match jacobian.eigenvalues() {
        Ok(values) => values.iter().map(|c| (c.re, c.im)).collect(),
        Err(_) => vec![(f64::NAN, f64::NAN); 4],
    };
    let h = arm.substep;
    let h_lambda_max = eigenvalues.iter().map(|e| h * e.0.hypot(e.1)).fold(0.0, f64::max);
    let rk4 = eigenvalues.iter().map(|e| rk4_amplification(h * e.0, h * e.1)).fold(0.0, f64::max);
    Stability { pose, sag, eigenvalues, h_lambda_max, rk4_amplification: rk4 }
}

/// The fraction of straight joint-space paths, from `starts` random start states (SPEC
/// §1.4 sampler, stream `seed`) to every free inverse-kinematic solution of every
/// destination, that pass through an obstacle. The joint ranges form a box, so a straight
/// path between two points inside them stays inside: only obstacles block it. `None` when
/// no destination has a free solution.
pub fn blocked_path_fraction(arm: &ArmParams, world: &World, starts: usize, seed: u64) -> Result<Option<f64>, NoFreeStart> {
    let goals: Vec<(u8, [f64; 2])> = (0..DESTINATIONS as u8)
        .flat_map(|k| world.free_ik_solutions(arm, world.destinations[k as usize]).into_iter().map(move |g| (k, g)))
        .collect();
    let mut rng = stream(seed, &[]);
    let (mut blocked, mut total) = (0usize, 0usize);
    for _ in 0..starts {
        for &(k, [g1, g2]) in &goals {
            let [s1, _, s2, _] = sampler::start_state(&mut rng, arm, world, k)?;
            let steps = 200;
            let hit = (1..steps).any(|i| {
                let t = i as f64 / steps as f64;
                world.collision(arm, s1 + t * (g1 - s1), s2 + t * (g2 - s2)).is_some()
            });
            blocked += hit as usize;
            total += 1;
        }
    }
    Ok((total > 0).then(|| blocked as f64 / total as f64))
}

/// Poses drawn by [`free_start_fraction`] and [`check_for_training`].
pub const START_PROBES: usize = 20_000;

/// The fraction of poses drawn uniformly over the joint ranges that are collision-free and
/// outside destination `first`'s tolerance: the sampler's acceptance rate for trials that
/// begin with `first`.
pub fn free_start_fraction(arm: &ArmParams, world: &World, first: u8, probes: usize) -> f64 {
    let mut rng = stream(0xF4EE, &[first as u64]);
    let [lo1, hi1] = world.theta1_range;
    let [lo2, hi2] = world.theta2_range;
    let free = (0..probes)
        .filter(|_| {
            let th1 = lo1 + (hi1 - lo1) * uniform(&mut rng);
            let th2 = lo2 + (hi2 - lo2) * uniform(&mut rng);
            world.collision(arm, th1, th2).is_none() && world.arrival(&forward_kinematics(arm, th1, th2).1, 1 << first).is_none()
        })
        .count();
    free as f64 / probes.max(1) as f64
}

/// Why a world cannot be trained in.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WorldProblem {
    #[error("world: destination D{} ({x}, {y}) has no collision-free inverse-kinematic solution inside the joint ranges: no \
        trial could reach it", destination + 1)]
    Unreachable { destination: u8, x: f64, y: f64 },
    #[error("world: none of {probes} random poses is a collision-free start away from D{}: check its obstacles, tolerance and \
        joint ranges", destination + 1)]
    NoFreeStart { destination: u8, probes: usize },
}

/// The checks a training world must pass, for the destinations its tasks use (`used`, bit k
/// for destination k): every used destination reachable by a collision-free inverse-kinematic
/// solution, and free start states for trials that begin at each (at least one in
/// [`START_PROBES`] uniform poses, so the sampler's bounded loop never runs out).
pub fn check_for_training(arm: &ArmParams, world: &World, used: u8) -> Result<(), WorldProblem> {
    for d in (0..DESTINATIONS as u8).filter(|d| used & (1 << d) != 0) {
        let [x, y] = world.destinations[d as usize];
        if world.free_ik_solutions(arm, [x, y]).is_empty() {
            return Err(WorldProblem::Unreachable { destination: d, x, y });
        }
        if free_start_fraction(arm, world, d, START_PROBES) == 0.0 {
            return Err(WorldProblem::NoFreeStart { destination: d, probes: START_PROBES });
        }
    }
    Ok(())
}

/// What `cqlarm world` reports of one destination.
#[derive(Clone, Debug)]
pub struct DestinationCheck {
    pub position: [f64; 2],
    /// Collision-free inverse-kinematic solutions (θ1, θ2).
    pub solutions: Vec<[f64; 2]>,
    /// The closed loop held at each solution.
    pub stability: Vec<Stability>,
    /// The sampler's acceptance rate for trials that begin here.
    pub free_starts: f64,
}

/// Everything `cqlarm world` reports.
#[derive(Clone, Debug)]
pub struct WorldCheck {
    pub destinations: Vec<DestinationCheck>,
    /// Starts drawn for [`WorldCheck::blocked_paths`].
    pub starts: usize,
    /// The fraction of straight paths blocked (`None` without a reachable destination or
    /// without free starts).
    pub blocked_paths: Option<f64>,
}

impl WorldCheck {
    /// The report as lines of text: per destination its solutions, their closed-loop
    /// stability and the free starts; then the blocked paths.
    pub fn lines(&self) -> Vec<String> {
        let mut out = Vec::new();
        for (k, d) in self.destinations.iter().enumerate() {
            let shown: Vec<String> = d.solutions.iter().map(|[a, b]| format!("({a:.3}, {b:.3})")).collect();
            out.push(format!(
                "D{} ({}, {}): {} collision-free inverse-kinematic solution(s) (θ1, θ2) {}",
                k + 1,
                d.position[0],
                d.position[1],
                d.solutions.len(),
                shown.join(" ")
            ));
            if d.solutions.is_empty() {
                out.push(format!("  warning: D{} cannot be reached without collision; training refuses tasks that use it", k + 1));
            }
            for st in &d.stability {
                let eig: Vec<String> = st
                    .eigenvalues
                    .iter()
                    .map(|&(re, im)| if im.abs() < 1e-9 { format!("{re:.1}") } else { format!("{re:.1}{:+.1}i", im) })
                    .collect();
                out.push(format!(
                    "  held at ({:.3}, {:.3}): gravity sag {:.3} / {:.3} rad; closed-loop eigenvalues {} 1/s; h·|λ|max = {:.3} \
                        (RK4's real-axis limit {:.3}), |R(hλ)| ≤ {:.4}: {}",
                    st.pose[0],
                    st.pose[1],
                    st.sag[0],
                    st.sag[1],
                    eig.join(", "),
                    st.h_lambda_max,
                    RK4_REAL_AXIS_LIMIT,
                    st.rk4_amplification,
                    if st.stable() { "stable" } else { "UNSTABLE: reduce the substep or the gains" }
                ));
            }
            out.push(format!("  free start states for trials that begin here: {:.1}% of uniform poses", 100.0 * d.free_starts));
            if d.free_starts == 0.0 {
                out.push("  warning: no free start state; training refuses tasks that begin here".into());
            }
        }
        match self.blocked_paths {
            Some(f) => {
                out.push(format!("straight joint-space paths from {} random starts blocked by obstacles: {:.1}%", self.starts, 100.0 * f))
            }
            None => out.push("straight joint-space paths: not measured (a destination without free solutions or free starts)".into()),
        }
        out
    }
}

/// The `world` command's analysis of `world` for `arm`.
pub fn check_world(arm: &ArmParams, world: &World, starts: usize) -> WorldCheck {
    let destinations = world
        .destinations
        .iter()
        .enumerate()
        .map(|(k, &d)| {
            let solutions = world.free_ik_solutions(arm, d);
            let stability = solutions.iter().map(|&s| closed_loop_stability(arm, s)).collect();
            DestinationCheck { position: d, solutions, stability, free_starts: free_start_fraction(arm, world, k as u8, START_PROBES) }
        })
        .collect::<Vec<_>>();
    let any_free = destinations.iter().all(|d| d.free_starts > 0.0);
    let blocked_paths = if any_free { blocked_path_fraction(arm, world, starts, 1).ok().flatten() } else { None };
    WorldCheck { destinations, starts, blocked_paths }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rk4_amplification_is_one_at_its_real_axis_limit() {
        assert!((rk4_amplification(-RK4_REAL_AXIS_LIMIT, 0.0) - 1.0).abs() < 1e-12);
        assert!(rk4_amplification(-1.0, 0.0) < 1.0);
        assert!(rk4_amplification(-3.0, 0.0) > 1.0);
        // exp(z) to fourth order near 0.
        assert!((rk4_amplification(-0.01, 0.0) - (-0.01f64).exp()).abs() < 1e-11);
    }

    #[test]
    fn the_default_servo_is_stable_at_every_destination_with_a_margin() {
        let arm = ArmParams::default();
        let world = World::default();
        for d in world.destinations {
            for s in world.free_ik_solutions(&arm, d) {
                let st = closed_loop_stability(&arm, s);
                assert!(st.stable(), "{st:?}");
                assert!(st.h_lambda_max < 0.5 * RK4_REAL_AXIS_LIMIT, "{st:?}");
                // Two modes per joint: 4 eigenvalues, complex ones in conjugate pairs.
                assert_eq!(st.eigenvalues.len(), 4);
            }
        }
        // |λ|max ≈ 19/s here, so a 0.2 s substep (h·|λ| ≈ 3.7) is outside RK4's region.
        let coarse = ArmParams { substep: 0.2, control_period: 0.2, ..ArmParams::default() };
        assert!(!closed_loop_stability(&coarse, [3.0, 1.0]).stable());
    }

    #[test]
    fn a_world_without_free_starts_fails_the_training_check() {
        let arm = ArmParams::default();
        let mut world = World::default();
        check_for_training(&arm, &world, 0b111).unwrap();
        world.tolerance = 2.0;
        assert!(matches!(check_for_training(&arm, &world, 0b001), Err(WorldProblem::NoFreeStart { destination: 0, .. })));
        let far = World { destinations: [[5.0, 5.0], [0.0, 0.75], [0.6, 0.25]], ..World::default() };
        assert!(matches!(check_for_training(&arm, &far, 0b001), Err(WorldProblem::Unreachable { destination: 0, .. })));
        assert!(check_for_training(&arm, &far, 0b110).is_ok(), "an unused destination may be unreachable");
    }
}
