//! The arm's physics (SPEC §1): the f32 lane kernel against the f64 reference, energy
//! conservation, fourth-order convergence, events at the substep, lane independence.

use cqlarm::arm::lanes::{ArmBatch, LaneKernel};
use cqlarm::arm::reference::{self, State};
use cqlarm::arm::world::{Circle, HalfPlane};
use cqlarm::arm::{sampler, ArmParams, Collision, Event, World};
use cqlarm::rng::{stream, uniform};
use cqlarm::simd::{Choice, Isa};

const ACTIONS: [f64; 11] = [-0.4, -0.2, -0.1, -0.05, -0.025, 0.0, 0.025, 0.05, 0.1, 0.2, 0.4];

fn random_action(rng: &mut impl rand_core::Rng) -> f64 {
    ACTIONS[(uniform(rng) * 11.0) as usize]
}

/// One period of one arm through the f32 kernel.
fn lane_period(kernel: &LaneKernel, z: &State, cmd: [f64; 2], mask: u8) -> (State, Option<Event>, u32) {
    let mut b = ArmBatch::new(1);
    b.set_state(0, z.map(|v| v as f32));
    (b.cmd1[0], b.cmd2[0], b.arrival_mask[0]) = (cmd[0] as f32, cmd[1] as f32, mask);
    kernel.step(&mut b);
    (b.state(0).map(f64::from), Event::from_code(b.event[0]), b.substep[0] as u32)
}

/// The same period through both implementations; they must agree on the event and, when
/// there is one, its substep. Returns the reference's (event, substeps, state).
fn both(arm: &ArmParams, world: &World, z: State, cmd: [f64; 2], mask: u8) -> (Option<Event>, u32, State) {
    let r = reference::control_period(arm, Some(world), &z, cmd, mask);
    let (_, event, substep) = lane_period(&LaneKernel::new(arm, Some(world)), &z, cmd, mask);
    assert_eq!(event, r.event, "f32 kernel and f64 reference disagree from {z:?}");
    if event.is_some() {
        assert_eq!(substep, r.substeps, "event substeps disagree from {z:?}");
    }
    (r.event, r.substeps, r.state)
}

#[test]
fn lane_kernel_matches_f64_reference_over_40_periods() {
    let arm = ArmParams::default();
    let kernel = LaneKernel::new(&arm, None);
    let mut rng = stream(11, &[]);
    let arms = 200;
    let mut batch = ArmBatch::new(arms);
    let mut exact: Vec<State> = (0..arms)
        .map(|_| {
            [0.8 + 4.7 * uniform(&mut rng), -2.0 + 4.0 * uniform(&mut rng), -2.3 + 4.6 * uniform(&mut rng), -2.0 + 4.0 * uniform(&mut rng)]
        })
        .collect();
    for (i, z) in exact.iter().enumerate() {
        batch.set_state(i, z.map(|v| v as f32));
    }
    let (mut worst_angle, mut worst_rate) = (0.0f64, 0.0f64);
    for _ in 0..40 {
        for i in 0..arms {
            let cmd = [random_action(&mut rng), random_action(&mut rng)];
            batch.cmd1[i] = cmd[0] as f32;
            batch.cmd2[i] = cmd[1] as f32;
            exact[i] = reference::control_period(&arm, None, &exact[i], cmd, 0).state;
        }
        kernel.step(&mut batch);
        assert!(batch.event.iter().all(|&e| e == 0), "no events without a world");
    }
    for (i, z) in exact.iter().enumerate() {
        let lane = batch.state(i);
        worst_angle = worst_angle.max((lane[0] as f64 - z[0]).abs()).max((lane[2] as f64 - z[2]).abs());
        worst_rate = worst_rate.max((lane[1] as f64 - z[1]).abs()).max((lane[3] as f64 - z[3]).abs());
    }
    assert!(worst_angle <= 1e-4, "worst angle error {worst_angle} rad");
    assert!(worst_rate <= 1e-3, "worst rate error {worst_rate} rad/s");
}

/// Largest |E(t) − E(0)| over 10 s of free motion, relative to the energy above the
/// hanging rest state, and the largest joint speed seen.
fn energy_drift(substep: f64, start: State) -> (f64, f64) {
    let arm = ArmParams { k1: [0.0; 2], k2: [0.0; 2], substep, ..ArmParams::default() };
    let e0 = arm.energy(&start);
    let scale = e0 - arm.energy(&[0.0; 4]);
    let (mut z, mut drift, mut speed) = (start, 0.0f64, 0.0f64);
    for _ in 0..200 {
        // 200 periods × 0.05 s = 10 s; the command does nothing with zero gains.
        z = reference::control_period(&arm, None, &z, [0.0, 0.0], 0).state;
        drift = drift.max((arm.energy(&z) - e0).abs() / scale);
        speed = speed.max(z[1].abs()).max(z[3].abs());
    }
    (drift, speed)
}

#[test]
fn energy_is_conserved_without_servo() {
    // Free swings from mid-height, at the default 500 Hz (peak speeds 12–30 rad/s).
    for start in [[1.0, 3.0, -0.5, -4.0], [1.5, 0.0, 0.5, 0.0], [2.0, -2.0, -0.8, 3.0]] {
        let (drift, speed) = energy_drift(0.002, start);
        assert!(drift <= 1e-6, "drift {drift:e} from {start:?} (max speed {speed})");
    }
    // Falls from near the top whip link 2 to 35–45 rad/s; 500 Hz then drifts by 1–3e-6, so
    // these are checked at 1 kHz, where RK4's truncation error is ~30× smaller.
    for start in [[2.0, 0.0, 1.0, 0.0], [3.1, 0.0, 0.1, 0.0]] {
        let (drift, speed) = energy_drift(0.001, start);
        assert!(speed > 30.0 && drift <= 1e-6, "drift {drift:e} from {start:?} (max speed {speed})");
    }
}

#[test]
fn rk4_error_falls_sixteenfold_when_the_substep_halves() {
    let base = ArmParams::default();
    let run = |substep: f64| -> State {
        let arm = ArmParams { substep, ..base.clone() };
        let mut z = [2.0, 1.5, 0.8, -2.0];
        for cmd in [[0.2, -0.1], [-0.4, 0.4], [0.1, 0.2], [0.0, -0.4]] {
            z = reference::control_period(&arm, None, &z, cmd, 0).state;
        }
        z
    };
    let truth = run(0.002 / 32.0);
    let err = |z: State| z.iter().zip(&truth).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let (e1, e2, e3) = (err(run(0.002)), err(run(0.001)), err(run(0.0005)));
    for ratio in [e1 / e2, e2 / e3] {
        assert!((13.0..19.0).contains(&ratio), "error ratios {} {} (errors {e1:e} {e2:e} {e3:e})", e1 / e2, e2 / e3);
    }
}

/// An arm frozen in place (no gravity, no servo, at rest) so a pose can be tested as is.
fn frozen() -> ArmParams {
    ArmParams { g: 0.0, k1: [0.0; 2], k2: [0.0; 2], ..ArmParams::default() }
}

fn open_world() -> World {
    World { circles: vec![], half_planes: vec![], ..World::default() }
}

fn collision(link1: bool, link2: bool) -> Option<Event> {
    Collision::from_links(link1, link2).map(Event::Collision)
}

#[test]
fn capsule_touching_a_circle_collides_and_one_just_clear_does_not() {
    let arm = frozen();
    // Pose: link 1 from the shoulder to (0.5, 0), link 2 from there up to (0.5, 0.5).
    let z = [std::f64::consts::FRAC_PI_2, 0.0, std::f64::consts::FRAC_PI_2, 0.0];
    let (radius, r) = (0.1, 0.02);
    // (nearest link point, outward direction, link 1 expected, link 2 expected): beside the
    // middle of each link and beyond each end cap.
    for (nearest, dir, l1, l2) in [
        ([0.25, 0.0], [0.0, -1.0], true, false),
        ([0.0, 0.0], [-1.0, 0.0], true, false),
        ([0.5, 0.25], [1.0, 0.0], false, true),
        ([0.5, 0.5], [0.0, 1.0], false, true),
    ] {
        for (margin, hit) in [(-1e-4, true), (1e-4, false)] {
            let d = radius + r + margin;
            let c = [nearest[0] + dir[0] * d, nearest[1] + dir[1] * d];
            let world = World { circles: vec![Circle { center: c, radius }], ..open_world() };
            let expected = if hit { collision(l1, l2) } else { None };
            let (event, substep, _) = both(&arm, &world, z, [0.0, 0.0], 0);
            assert_eq!(event, expected, "circle at {c:?}, clearance {margin}");
            if hit {
                assert_eq!(substep, 1);
            }
        }
    }
}

#[test]
fn capsule_touching_a_half_plane_collides() {
    let arm = frozen();
    // θ1 = 1.0, θ2 = 0: both links in a straight line down-right; tip at y = −cos(1.0).
    let z = [1.0, 0.0, 0.0, 0.0];
    let tip_y = -1.0f64.cos();
    let elbow_y = -0.5 * 1.0f64.cos();
    let floor = |offset: f64| World { half_planes: vec![HalfPlane { normal: [0.0, 1.0], offset }], ..open_world() };
    let r = 0.02;
    assert_eq!(both(&arm, &floor(tip_y - r - 1e-4), z, [0.0; 2], 0).0, None);
    assert_eq!(both(&arm, &floor(tip_y - r + 1e-4), z, [0.0; 2], 0).0, collision(false, true));
    // A floor up to the elbow touches both capsules (the elbow belongs to each).
    assert_eq!(both(&arm, &floor(elbow_y - r + 1e-4), z, [0.0; 2], 0).0, collision(true, true));
    // A tilted wall x ≥ … given by an unnormalised normal, loaded from TOML.
    let wall = World::from_toml(
        "destinations = [[-0.55, 0.35], [0.0, 0.75], [0.6, 0.25]]\n[[half_planes]]\nnormal = [-2.0, 0.0]\noffset = -1.7\n",
    )
    .unwrap();
    // Solid region −x ≤ −0.85, i.e. x ≥ 0.85; the tip is at x = sin(1.0) ≈ 0.841 (+ r = 0.861).
    assert_eq!(both(&arm, &wall, z, [0.0; 2], 0).0, collision(false, true));
}

#[test]
fn joint_limits_map_to_their_own_link() {
    let world = open_world();
    // Moving joints: the arm swings across a limit within the period.
    let arm = ArmParams { g: 0.0, k1: [0.0; 2], k2: [0.0; 2], ..ArmParams::default() };
    let lo1 = world.theta1_range[0];
    let hi2 = world.theta2_range[1];
    let (event, substep, state) = both(&arm, &world, [lo1 + 0.05, -3.0, 0.0, 0.0], [0.0; 2], 0);
    assert_eq!(event, collision(true, false));
    assert!(substep > 1 && substep < 25 && state[0] <= lo1, "joint 1 at {} after {substep}", state[0]);
    let (event, _, state) = both(&arm, &world, [2.0, 0.0, hi2 - 0.05, 3.0], [0.0; 2], 0);
    assert_eq!(event, collision(false, true));
    assert!(state[2] >= hi2);
}

#[test]
fn fast_swing_through_a_thin_obstacle_is_caught_at_the_substep() {
    // No servo, no gravity: the straight arm spins at 8 rad/s, 0.4 rad per period.
    let arm = frozen();
    let start = [std::f64::consts::FRAC_PI_2, 8.0, 0.0, 0.0];
    let angle = start[0] + 0.2;
    let thin = Circle { center: [0.9 * angle.sin(), -0.9 * angle.cos()], radius: 0.002 };
    let world = World { circles: vec![thin.clone()], ..open_world() };
    let (event, substep, state) = both(&arm, &world, start, [0.0; 2], 0);
    assert_eq!(event, collision(false, true));
    assert!((10..=15).contains(&substep), "caught at substep {substep}");
    // The state is the first touching one: the previous substep is still clear.
    let touches = |th1: f64| World { circles: vec![thin.clone()], ..open_world() }.collision(&arm, th1, 0.0).is_some();
    assert!(touches(state[0]) && !touches(state[0] - 8.0 * arm.substep));
    // Checking only at the end of the period would have missed it.
    let end = reference::control_period(&arm, None, &start, [0.0; 2], 0).state;
    assert!(end[0] > angle + 0.1 && !touches(end[0]));
}

#[test]
fn arrival_is_caught_at_the_substep_and_only_for_destinations_in_the_mask() {
    let arm = frozen();
    let world = open_world();
    let d = world.destinations[1];
    // Swing the shoulder at 3 rad/s (0.15 rad per period) towards an inverse-kinematic
    // pose of D2, starting 0.15 rad short of it.
    let [th1, th2] = world.free_ik_solutions(&arm, d)[0];
    let start = [th1 - 0.15, 3.0, th2, 0.0];
    let (event, substep, state) = both(&arm, &world, start, [0.0; 2], 0b010);
    assert_eq!(event, Some(Event::Arrival { destination: 1 }));
    assert!(substep > 1 && substep < 25, "arrived at substep {substep}");
    let (_, p2) = cqlarm::arm::world::forward_kinematics(&arm, state[0], state[2]);
    assert!((p2[0] - d[0]).hypot(p2[1] - d[1]) <= world.tolerance);
    // The substep before was still outside the tolerance.
    let (_, before) = cqlarm::arm::world::forward_kinematics(&arm, state[0] - 3.0 * arm.substep, state[2]);
    assert!((before[0] - d[0]).hypot(before[1] - d[1]) > world.tolerance);
    // With only other destinations in the mask, passing D2 does nothing.
    assert_eq!(both(&arm, &world, start, [0.0; 2], 0b101).0, None);
}

#[test]
fn non_finite_state_is_an_event_never_propagated() {
    let arm = ArmParams { k1: [1e9, 1e9], ..ArmParams::default() };
    let kernel = LaneKernel::new(&arm, None);
    let z = [2.0, 0.0, 0.5, 0.0];
    let mut lane = (z, None, 0);
    let mut exact = reference::control_period(&arm, None, &z, [0.4, 0.4], 0);
    for _ in 0..10 {
        if lane.1.is_none() {
            lane = lane_period(&kernel, &lane.0, [0.4, 0.4], 0);
        }
        if exact.event.is_none() {
            exact = reference::control_period(&arm, None, &exact.state, [0.4, 0.4], 0);
        }
    }
    assert_eq!(lane.1, Some(Event::NonFinite));
    assert_eq!(exact.event, Some(Event::NonFinite));
    assert!(lane.0.iter().chain(&exact.state).all(|v| v.is_finite()));
}

/// Arm `who`'s per-period (state bits, event, substep) when it sits at lane `lane` of a
/// batch of `size` random arms, stepped on `threads` threads with instruction set and lane
/// width `choice`.
fn trajectory(who: u64, lane: usize, size: usize, threads: usize, choice: Choice) -> Vec<([u32; 4], u8, u8)> {
    trajectory_solo(who, lane, size, threads, choice, 0)
}

/// [`trajectory`] with batches of at most `solo` arms run one at a time in the width-1 build.
fn trajectory_solo(who: u64, lane: usize, size: usize, threads: usize, choice: Choice, solo: usize) -> Vec<([u32; 4], u8, u8)> {
    let arm = ArmParams::default();
    let world = World::default();
    let kernel = LaneKernel::new(&arm, Some(&world)).with_choice(choice).with_solo(solo);
    // Arm ids: `who` at `lane`, the others get ids that differ from it.
    let ids: Vec<u64> = (0..size).map(|i| if i == lane { who } else { 1_000_000 + i as u64 * 7 + size as u64 }).collect();
    let mut rngs: Vec<_> = ids.iter().map(|&id| stream(5, &[id])).collect();
    let mut batch = ArmBatch::new(size);
    for i in 0..size {
        let z = sampler::start_state(&mut rngs[i], &arm, &world, 0).unwrap();
        batch.set_state(i, z.map(|v| v as f32));
        batch.arrival_mask[i] = 0b111;
    }
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    let mut out = Vec::new();
    for _ in 0..30 {
        for i in 0..size {
            if batch.event[i] != 0 {
                let z = sampler::start_state(&mut rngs[i], &arm, &world, 0).unwrap();
                batch.set_state(i, z.map(|v| v as f32));
            }
            batch.cmd1[i] = random_action(&mut rngs[i]) as f32;
            batch.cmd2[i] = random_action(&mut rngs[i]) as f32;
        }
        pool.install(|| kernel.step_par(&mut batch));
        out.push((batch.state(lane).map(f32::to_bits), batch.event[lane], batch.substep[lane]));
    }
    out
}

#[test]
fn arm_trajectory_is_bitwise_identical_across_lanes_batch_sizes_threads_isas_and_lane_widths() {
    let alone = trajectory(42, 0, 1, 1, Choice { isa: Isa::Generic, lanes: 8 });
    assert!(alone.iter().any(|t| t.1 != 0), "the trajectory should include events");
    // The width-1 build, alone and for a small batch, under every instruction set.
    for &choice in &Choice::available() {
        assert_eq!(trajectory_solo(42, 0, 1, 1, choice, usize::MAX), alone, "width 1, {choice}");
        assert_eq!(trajectory_solo(42, 3, 7, 1, choice, usize::MAX), alone, "width 1, lane 3 of 7, {choice}");
    }
    let choices = Choice::available();
    assert_eq!(choices.len(), 2 * Isa::available().len(), "every instruction set at 8 and 16 lanes");
    for (lane, size) in [(3, 7), (37, 64), (500, 1000), (999, 1000)] {
        for threads in [1, 2] {
            for &choice in &choices {
                assert_eq!(trajectory(42, lane, size, threads, choice), alone, "lane {lane} of {size}, {threads} threads, {choice}");
            }
        }
    }
}

/// Every lane of a batch of random arms, period after period (lanes with an event restart),
/// under every instruction set and lane width this CPU runs: the same state bits, events and
/// substeps as the portable 8-lane kernel. 37 arms, so the last chunk has padding lanes.
#[test]
fn every_lane_of_a_batch_is_bitwise_identical_across_isas_and_lane_widths() {
    let arm = ArmParams::default();
    let world = World::default();
    // Batches of at most `solo` lanes run them one at a time in the width-1 build.
    let run_solo = |choice: Choice, solo: usize| {
        let kernel = LaneKernel::new(&arm, Some(&world)).with_choice(choice).with_solo(solo);
        let mut rng = stream(11, &[]);
        let mut batch = ArmBatch::new(37);
        let mut out = Vec::new();
        for period in 0..60 {
            for i in 0..batch.len() {
                if period == 0 || batch.event[i] != 0 {
                    let z = sampler::start_state(&mut rng, &arm, &world, 0).unwrap();
                    batch.set_state(i, z.map(|v| v as f32));
                    batch.arrival_mask[i] = (i % 8) as u8;
                    batch.label_mask[i] = if i % 3 == 0 { 0 } else { 0b111 };
                }
                batch.cmd1[i] = random_action(&mut rng) as f32;
                batch.cmd2[i] = random_action(&mut rng) as f32;
            }
            kernel.step(&mut batch);
            out.push(
                (0..batch.len())
                    .map(|i| {
                        let labels = (batch.labels[i], batch.label_speed[i].to_bits());
                        (batch.state(i).map(f32::to_bits), batch.event[i], batch.substep[i], labels)
                    })
                    .collect::<Vec<_>>(),
            );
        }
        out
    };
    let run = |choice: Choice| run_solo(choice, 0);
    let want = run(Choice { isa: Isa::Generic, lanes: 8 });
    let events: usize = want.iter().flatten().filter(|l| l.1 != 0).count();
    assert!(events > 100, "the periods should include many events ({events})");
    let labelled: usize = want.iter().flatten().filter(|l| l.3 .0 != 0).count();
    assert!(labelled > 10, "the periods should include many labels ({labelled})");
    for choice in Choice::available() {
        assert!(run(choice) == want, "{choice} differs from genericx8");
    }
    // Every lane alone in the width-1 build: the same bits.
    for choice in Choice::available() {
        assert!(run_solo(choice, usize::MAX) == want, "width 1 under {choice} differs from genericx8");
    }
}

/// `step_some` with few lanes in use steps only those, each alone in the width-1 build, and
/// gives them the bits of a whole-batch step; with many in use it steps the batch.
#[test]
fn step_some_gives_the_lanes_in_use_the_bits_of_a_whole_step() {
    let arm = ArmParams::default();
    let world = World::default();
    let mut rng = stream(12, &[]);
    let mut template = ArmBatch::new(16);
    for i in 0..16 {
        let z = sampler::start_state(&mut rng, &arm, &world, 0).unwrap();
        template.set_state(i, z.map(|v| v as f32));
        template.cmd1[i] = random_action(&mut rng) as f32;
        template.cmd2[i] = random_action(&mut rng) as f32;
        template.arrival_mask[i] = 0b111;
    }
    let kernel = LaneKernel::new(&arm, Some(&world)).with_solo(2);
    let mut whole = template.clone();
    kernel.step(&mut whole);
    for used in [vec![5], vec![0, 15], vec![1, 2, 3, 9]] {
        let mut some = template.clone();
        kernel.step_some(&mut some, |i| used.contains(&i));
        for &i in &used {
            assert_eq!(some.state(i).map(f32::to_bits), whole.state(i).map(f32::to_bits), "lane {i} of {used:?}");
            assert_eq!((some.event[i], some.substep[i]), (whole.event[i], whole.substep[i]));
        }
        if used.len() <= 2 {
            let idle = (0..16).find(|i| !used.contains(i)).unwrap();
            assert_eq!(some.state(idle), template.state(idle), "a lane not in use is skipped");
        }
    }
}

#[test]
fn lane_kernel_and_reference_report_the_same_events_in_the_default_world() {
    let arm = ArmParams::default();
    let world = World::default();
    let kernel = LaneKernel::new(&arm, Some(&world));
    let mut rng = stream(3, &[]);
    let (mut periods, mut same, mut collisions, mut arrivals) = (0, 0, 0, 0);
    for _ in 0..400 {
        let mut z = sampler::start_state(&mut rng, &arm, &world, 0).unwrap();
        for _ in 0..40 {
            let cmd = [random_action(&mut rng), random_action(&mut rng)];
            let exact = reference::control_period(&arm, Some(&world), &z, cmd, 0b111);
            let (_, event, substep) = lane_period(&kernel, &z, cmd, 0b111);
            periods += 1;
            same += (event == exact.event && (event.is_none() || substep == exact.substeps)) as usize;
            match exact.event {
                None => z = exact.state,
                Some(Event::Arrival { .. }) => {
                    arrivals += 1;
                    break;
                }
                Some(_) => {
                    collisions += 1;
                    break;
                }
            }
        }
    }
    // Only borderline contacts (f32 vs f64 rounding at the boundary) may differ.
    assert!(collisions > 100 && arrivals > 0, "events seen: {collisions} collisions, {arrivals} arrivals");
    assert!(same as f64 >= 0.999 * periods as f64, "{same} of {periods} periods agree");
}

/// The labels of a reward machine's events (the destinations a hand enters, SPEC §1.4): the
/// lane kernel's against the f64 reference's over random periods of the default world, with
/// every destination labelled and the arrival mask varied. A labelled destination does not
/// end the period; the first label's joint speed agrees to f32 precision. Only borderline
/// entries (f32 vs f64 rounding at a tolerance circle) may differ: at most 1 %.
#[test]
fn lane_kernel_and_reference_record_the_same_labels() {
    let arm = ArmParams::default();
    let world = World::default();
    let kernel = LaneKernel::new(&arm, Some(&world));
    let mut rng = stream(5, &[]);
    let (mut periods, mut same, mut labelled, mut passed) = (0, 0, 0, 0);
    for start in 0..1200 {
        let arrival_mask = [0b000, 0b001, 0b010, 0b100][start % 4];
        let mut z = sampler::start_state(&mut rng, &arm, &world, 0).unwrap();
        for _ in 0..60 {
            let cmd = [random_action(&mut rng), random_action(&mut rng)];
            let exact = reference::labelled_period(&arm, Some(&world), &z, cmd, arrival_mask, 0b111);
            let mut b = ArmBatch::new(1);
            b.set_state(0, z.map(|v| v as f32));
            (b.cmd1[0], b.cmd2[0], b.arrival_mask[0], b.label_mask[0]) = (cmd[0] as f32, cmd[1] as f32, arrival_mask, 0b111);
            kernel.step(&mut b);
            periods += 1;
            if b.labels[0] == exact.labels && Event::from_code(b.event[0]) == exact.event {
                same += 1;
                if exact.labels != 0 {
                    labelled += 1;
                    let speed = b.label_speed[0] as f64;
                    assert!(
                        (speed - exact.label_speed).abs() <= 1e-3 * (1.0 + exact.label_speed),
                        "label speed {speed} vs {}",
                        exact.label_speed
                    );
                }
                // A label outside the arrival mask that did not end the period.
                passed += usize::from(exact.labels & !arrival_mask != 0 && exact.event.is_none());
            }
            if exact.event.is_some() {
                break;
            }
            z = exact.state;
        }
    }
    assert!(same as f64 >= 0.99 * periods as f64, "labels agree on {same} of {periods} periods");
    assert!(labelled > 100 && passed > 20, "the periods should include many labels ({labelled}) and passes ({passed})");
}
