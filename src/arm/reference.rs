//! The scalar f64 reference of the arm (SPEC §1.2–§1.4): the derivative, one RK4 substep,
//! one control period with the PD servo inside the ODE, and event detection at every
//! substep. Written for clarity; the batched f32 kernel (`lanes.rs`) is tested against it.

use super::world::{forward_kinematics, DESTINATIONS};
use super::{ArmParams, Event, World};

/// State z = [θ1, θ̇1, θ2, θ̇2] (rad, rad/s), the paper's order.
pub type State = [f64; 4];

/// dz/dt at state z with servo set-points θ_ref = [θ_ref,1, θ_ref,2].
///
/// The torque τ_j = k1_j (θ_ref,j − θ_j) − k2_j θ̇_j is recomputed from z at every call, so
/// every RK4 stage sees the servo's response to that stage's state (SPEC §1.3).
/// Then M(q) q̈ = τ − c(q, q̇) − G(q) is solved by Cramer's rule (SPEC §1.2).
pub fn derivative(p: &ArmParams, z: &State, th_ref: [f64; 2]) -> State {
    let [th1, thd1, th2, thd2] = *z;
    let (m11, m12, m22) = p.mass_matrix(th2);
    let k = p.coefficients();
    let h = k.b * th2.sin();
    let c = [-h * (2.0 * thd1 * thd2 + thd2 * thd2), h * thd1 * thd1];
    let s12 = (th1 + th2).sin();
    let gravity = [k.ga * th1.sin() + k.gb * s12, k.gb * s12];
    let tau = [p.k1[0] * (th_ref[0] - th1) - p.k2[0] * thd1, p.k1[1] * (th_ref[1] - th2) - p.k2[1] * thd2];
    let rhs = [tau[0] - c[0] - gravity[0], tau[1] - c[1] - gravity[1]];
    let det = m11 * m22 - m12 * m12;
    let thdd1 = (m22 * rhs[0] - m12 * rhs[1]) / det;
    let thdd2 = (m11 * rhs[1] - m12 * rhs[0]) / det;
    [thd1, thdd1, thd2, thdd2]
}

/// One classical 4th-order Runge–Kutta step of size h.
pub fn rk4_substep(p: &ArmParams, z: &State, th_ref: [f64; 2], h: f64) -> State {
    let shifted = |k: &State, f: f64| -> State { std::array::from_fn(|i| z[i] + f * k[i]) };
    let k1 = derivative(p, z, th_ref);
    let k2 = derivative(p, &shifted(&k1, h / 2.0), th_ref);
    let k3 = derivative(p, &shifted(&k2, h / 2.0), th_ref);
    let k4 = derivative(p, &shifted(&k3, h), th_ref);
    std::array::from_fn(|i| z[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
}

/// What one control period ended in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Period {
    /// The state at the end of the period, or at the event's substep.
    pub state: State,
    /// The event that ended the period early, if any.
    pub event: Option<Event>,
    /// Substeps taken (1 ..= T_c/h); the event, if any, happened at the last of them.
    pub substeps: u32,
    /// The destinations of the arrival and label masks that the hand was within the
    /// tolerance of at some substep taken (bit k for destination k).
    pub labels: u8,
    /// |θ̇1| + |θ̇2| at the first substep that set a label (0 without one).
    pub label_speed: f64,
}

/// One control period: the command Δθ sets θ_ref = θ(now) + Δθ, held for T_c / h substeps.
///
/// With a world, collisions and arrival at the destinations in `arrival_mask` (bit k for
/// destination k) are checked after every substep; the first event ends the period at that
/// substep. A collision found at the same substep as an arrival wins. A state that stops
/// being finite ends the period with [`Event::NonFinite`] and the last finite state.
pub fn control_period(p: &ArmParams, world: Option<&World>, z: &State, command: [f64; 2], arrival_mask: u8) -> Period {
    labelled_period(p, world, z, command, arrival_mask, 0)
}

/// [`control_period`] that also records the destinations of `arrival_mask | label_mask`
/// the hand enters (within the tolerance at a substep, the last one included), without
/// ending the period at those of `label_mask` alone: the events of a reward machine.
pub fn labelled_period(p: &ArmParams, world: Option<&World>, z: &State, command: [f64; 2], arrival_mask: u8, label_mask: u8) -> Period {
    let th_ref = [z[0] + command[0], z[2] + command[1]];
    let n = p.substeps();
    let mut state = *z;
    let (mut labels, mut label_speed) = (0u8, 0.0);
    for s in 1..=n {
        let next = rk4_substep(p, &state, th_ref, p.substep);
        if next.iter().any(|v| !v.is_finite()) {
            return Period { state, event: Some(Event::NonFinite), substeps: s, labels, label_speed };
        }
        state = next;
        if let Some(w) = world {
            let (_, p2) = forward_kinematics(p, state[0], state[2]);
            let within =
                (0..DESTINATIONS as u8).fold(0u8, |m, k| m | w.arrival(&p2, (arrival_mask | label_mask) & (1 << k)).map_or(0, |k| 1 << k));
            if within != 0 && labels == 0 {
                label_speed = state[1].abs() + state[3].abs();
            }
            labels |= within;
        }
        if let Some(event) = world.and_then(|w| check_events(p, w, &state, arrival_mask)) {
            return Period { state, event: Some(event), substeps: s, labels, label_speed };
        }
    }
    Period { state, event: None, substeps: n, labels, label_speed }
}

/// The event of state z in the world, collisions before arrivals.
pub fn check_events(p: &ArmParams, world: &World, z: &State, arrival_mask: u8) -> Option<Event> {
    if let Some(c) = world.collision(p, z[0], z[2]) {
        return Some(Event::Collision(c));
    }
    let (_, p2) = forward_kinematics(p, z[0], z[2]);
    world.arrival(&p2, arrival_mask).map(|destination| Event::Arrival { destination })
}
