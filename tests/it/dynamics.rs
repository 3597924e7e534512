//! The dynamics against references that do not share the program's equations (SPEC §1.2–§1.4):
//! the mass matrix, Coriolis and gravity terms are derived here again from first principles —
//! the kinetic and potential energy of two rigid links written from their kinematics — and
//! the reference derivative must match the Euler–Lagrange accelerations they give; the PD
//! servo settles where its gains say; a collision wins over an arrival at the same substep.

use cqlarm::arm::lanes::{ArmBatch, LaneKernel};
use cqlarm::arm::reference::{control_period, derivative};
use cqlarm::arm::world::Circle;
use cqlarm::arm::{ArmParams, Collision, Event, World};

/// Kinetic energy of the arm at (q, q̇), from the velocities of the two centres of mass and
/// the links' angular velocities (ω1 = θ̇1, ω2 = θ̇1 + θ̇2) — not from the mass matrix.
fn kinetic(p: &ArmParams, q: [f64; 2], qd: [f64; 2]) -> f64 {
    let (a, b) = (q[0], q[0] + q[1]);
    let (wa, wb) = (qd[0], qd[0] + qd[1]);
    // Centre of mass 1 at lc1 (sin a, −cos a); 2 at l1 (sin a, −cos a) + lc2 (sin b, −cos b).
    let v1 = [p.lc1 * a.cos() * wa, p.lc1 * a.sin() * wa];
    let v2 = [p.l1 * a.cos() * wa + p.lc2 * b.cos() * wb, p.l1 * a.sin() * wa + p.lc2 * b.sin() * wb];
    0.5 * p.m1 * (v1[0] * v1[0] + v1[1] * v1[1])
        + 0.5 * p.i1 * wa * wa
        + 0.5 * p.m2 * (v2[0] * v2[0] + v2[1] * v2[1])
        + 0.5 * p.i2 * wb * wb
}

/// Potential energy: both masses at the heights of their centres, g along −y.
fn potential(p: &ArmParams, q: [f64; 2]) -> f64 {
    let (a, b) = (q[0], q[0] + q[1]);
    p.m1 * p.g * (-p.lc1 * a.cos()) + p.m2 * p.g * (-p.l1 * a.cos() - p.lc2 * b.cos())
}

/// M(q) by polarisation of the kinetic energy: T(q̇) = ½ q̇ᵀ M q̇.
fn mass(p: &ArmParams, q: [f64; 2]) -> [[f64; 2]; 2] {
    let t = |qd: [f64; 2]| kinetic(p, q, qd);
    let m11 = 2.0 * t([1.0, 0.0]);
    let m22 = 2.0 * t([0.0, 1.0]);
    let m12 = t([1.0, 1.0]) - t([1.0, 0.0]) - t([0.0, 1.0]);
    [[m11, m12], [m12, m22]]
}

/// The Euler–Lagrange accelerations with joint torques τ: M q̈ = τ − c − ∂V/∂q, where
/// c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k and the derivatives are central
/// differences of the energies above.
fn lagrange_acceleration(p: &ArmParams, q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
    let h = 1e-6;
    let shifted = |k: usize, d: f64| {
        let mut x = q;
        x[k] += d;
        x
    };
    let dm: Vec<[[f64; 2]; 2]> = (0..2)
        .map(|k| {
            let (a, b) = (mass(p, shifted(k, h)), mass(p, shifted(k, -h)));
            [
                [(a[0][0] - b[0][0]) / (2.0 * h), (a[0][1] - b[0][1]) / (2.0 * h)],
                [(a[1][0] - b[1][0]) / (2.0 * h), (a[1][1] - b[1][1]) / (2.0 * h)],
            ]
        })
        .collect();
    let grad_v: Vec<f64> = (0..2).map(|k| (potential(p, shifted(k, h)) - potential(p, shifted(k, -h))) / (2.0 * h)).collect();
    let c: Vec<f64> = (0..2)
        .map(|i| {
            let mut s = 0.0;
            for j in 0..2 {
                for k in 0..2 {
                    s += (dm[k][i][j] - 0.5 * dm[i][j][k]) * qd[j] * qd[k];
                }
            }
            s
        })
        .collect();
    let m = mass(p, q);
    let rhs = [tau[0] - c[0] - grad_v[0], tau[1] - c[1] - grad_v[1]];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    [(m[1][1] * rhs[0] - m[0][1] * rhs[1]) / det, (m[0][0] * rhs[1] - m[1][0] * rhs[0]) / det]
}

/// A few configurations and velocities, and two arms (the SPEC's and an asymmetric one whose
/// terms cannot cancel by symmetry).
fn cases() -> Vec<(ArmParams, [f64; 4])> {
    let odd = ArmParams { l1: 0.6, l2: 0.4, m1: 1.3, m2: 0.7, lc1: 0.35, lc2: 0.15, i1: 0.05, i2: 0.02, g: 9.81, ..ArmParams::default() };
    let mut out = Vec::new();
    for arm in [ArmParams::default(), odd] {
        for z in [[1.0, 0.0, 0.5, 0.0], [2.3, 1.5, -1.2, -0.7], [3.9, -2.0, 2.0, 3.0], [5.2, 0.3, 0.1, -4.0]] {
            out.push((arm.clone(), z));
        }
    }
    out
}

/// Property: the program's mass matrix equals the one derived here from the links' kinetic
/// energy, entry by entry to 1e-12 (a wrong inertia term, e.g. I2 dropped from M12, or a
/// factor of 2 in the cos θ2 term, is off by ≥ 1e-3).
#[test]
fn mass_matrix_matches_the_kinetic_energy_of_the_links() {
    for (arm, z) in cases() {
        let (m11, m12, m22) = arm.mass_matrix(z[2]);
        let m = mass(&arm, [z[0], z[2]]);
        for (got, want, what) in [(m11, m[0][0], "M11"), (m12, m[0][1], "M12"), (m22, m[1][1], "M22")] {
            assert!((got - want).abs() < 1e-12, "{what} at {z:?}: {got} vs {want}");
        }
    }
}

/// Property: with the servo off, the reference derivative's accelerations equal the
/// Euler–Lagrange accelerations of the energies derived here (Coriolis and gravity terms
/// included), to 1e-6 rad/s² (the central differences' error is ≈ 1e-9).
#[test]
fn accelerations_match_euler_lagrange_of_the_derived_energies() {
    for (mut arm, z) in cases() {
        arm.k1 = [0.0, 0.0];
        arm.k2 = [0.0, 0.0];
        let d = derivative(&arm, &z, [0.0, 0.0]);
        let want = lagrange_acceleration(&arm, [z[0], z[2]], [z[1], z[3]], [0.0, 0.0]);
        assert!((d[1] - want[0]).abs() < 1e-6 && (d[3] - want[1]).abs() < 1e-6, "at {z:?}: ({}, {}) vs {want:?}", d[1], d[3]);
        assert_eq!((d[0], d[2]), (z[1], z[3]), "dθ/dt is the velocity");
    }
}

/// Property: the servo's torque is τ_j = k1_j (θ_ref,j − θ_j) − k2_j θ̇_j, per joint: the
/// derivative equals the Euler–Lagrange acceleration with that torque (a swapped sign or
/// the joints' gains exchanged are off by ≥ 1 rad/s² here).
#[test]
fn the_servo_torque_has_the_gains_of_its_own_joint() {
    for (arm, z) in cases() {
        let th_ref = [z[0] + 0.2, z[2] - 0.1];
        let tau = [arm.k1[0] * (th_ref[0] - z[0]) - arm.k2[0] * z[1], arm.k1[1] * (th_ref[1] - z[2]) - arm.k2[1] * z[3]];
        let d = derivative(&arm, &z, th_ref);
        let want = lagrange_acceleration(&arm, [z[0], z[2]], [z[1], z[3]], tau);
        assert!((d[1] - want[0]).abs() < 1e-6 && (d[3] - want[1]).abs() < 1e-6, "at {z:?}: ({}, {}) vs {want:?}", d[1], d[3]);
    }
}

/// A long control period (250 substeps of 10 ms: 2.5 s, RK4 well inside its region here).
fn long_period() -> ArmParams {
    ArmParams { control_period: 2.5, substep: 0.01, ..ArmParams::default() }
}

/// Property: held at a set-point for 2.5 s (the slowest closed-loop mode decays as e^{−5.9 t},
/// e^{−14} here), the arm comes to rest where the servo balances gravity,
/// k1_j (θ_ref,j − θ_j) = G_j(θ): without gravity exactly at the set-point (to 1e-4 rad), with
/// gravity short of it by the sag G_j/k1_j, as the gains of each joint say.
#[test]
fn a_held_set_point_settles_to_the_target_minus_the_gravity_sag() {
    let arm = long_period();
    let start = [2.0, 0.0, 1.0, 0.0];
    let command = [0.3, -0.25];
    let target = [start[0] + command[0], start[2] + command[1]];
    let free = ArmParams { g: 0.0, ..arm.clone() };
    let end = control_period(&free, None, &start, command, 0).state;
    assert!((end[0] - target[0]).abs() < 1e-4 && (end[2] - target[1]).abs() < 1e-4, "no gravity: {end:?} vs {target:?}");
    assert!(end[1].abs() < 1e-3 && end[3].abs() < 1e-3, "at rest: {end:?}");
    let end = control_period(&arm, None, &start, command, 0).state;
    let (a, b) = (end[0], end[0] + end[2]);
    let g1 = (arm.m1 * arm.lc1 + arm.m2 * arm.l1) * arm.g * a.sin() + arm.m2 * arm.lc2 * arm.g * b.sin();
    let g2 = arm.m2 * arm.lc2 * arm.g * b.sin();
    let sag = [target[0] - end[0], target[1] - end[2]];
    assert!(
        (sag[0] - g1 / arm.k1[0]).abs() < 1e-4 && (sag[1] - g2 / arm.k1[1]).abs() < 1e-4,
        "sag {sag:?} vs G/k1 ({}, {})",
        g1 / arm.k1[0],
        g2 / arm.k1[1]
    );
    assert!(sag[0].abs() > 0.02 && sag[1].abs() > 0.02, "a visible sag on both joints here ({sag:?}), so the check means something");
}

/// Property: when a collision and an arrival happen at the same substep, the collision wins,
/// in the reference and in the lane kernel: the end-effector starts inside D1's tolerance
/// and touching a small obstacle placed there.
#[test]
fn a_collision_wins_over_an_arrival_at_the_same_substep() {
    let arm = ArmParams::default();
    let z = [2.0, 0.0, 1.0, 0.0];
    let (_, p2) = cqlarm::arm::world::forward_kinematics(&arm, z[0], z[2]);
    let world =
        World { destinations: [p2, [0.0, 0.75], [0.6, 0.25]], circles: vec![Circle { center: p2, radius: 0.01 }], ..World::default() };
    let r = control_period(&arm, Some(&world), &z, [0.0, 0.0], 0b001);
    assert_eq!((r.event, r.substeps), (Some(Event::Collision(Collision { link1: false, link2: true })), 1));
    let mut b = ArmBatch::new(1);
    b.set_state(0, z.map(|v| v as f32));
    b.arrival_mask[0] = 0b001;
    LaneKernel::new(&arm, Some(&world)).step(&mut b);
    assert_eq!((Event::from_code(b.event[0]), b.substep[0]), (r.event, 1));
    // Without the obstacle the same start is an arrival.
    let open = World { circles: vec![], ..world };
    assert_eq!(control_period(&arm, Some(&open), &z, [0.0, 0.0], 0b001).event, Some(Event::Arrival { destination: 0 }));
}
