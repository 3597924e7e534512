//! The CMAC and the CQ-L learning rule (SPEC §3–§4) against hand computations on small
//! tables: the posterior (Eq. 5), the Q, gating and bias updates (Eqs. 8–10) and the paper's
//! rules on when each applies.

use cqlarm::cmac::{Encoder, QTable, CELLS, TILINGS};
use cqlarm::learner::{Architecture, Cells, Counterfactual, Learner, LearnerConfig, Phase, Rules, Transition};
use cqlarm::rng::{stream, uniform};
use cqlarm::tasks::{elemental, Task};

/// α_Q/σ² = 0.045/0.09 = 0.5: the step the hand computations below use.
fn config() -> LearnerConfig {
    LearnerConfig { alpha_q: 0.045, sigma: 0.3, gating_rate: 0.1, bias_rate: 0.2, ..LearnerConfig::default() }
}

/// T1, T2, T3 and C1 (task 3).
fn tasks() -> Vec<Task> {
    let mut t = elemental();
    t.push(Task::of(&[0, 2]));
    t
}

/// Cells of two inputs that share no cell in any tiling.
const X: Cells = [10, 20, 30, 40];
const Y: Cells = [11, 21, 31, 41];

/// A learner whose module i predicts, at x, q_{i,j}(x, a) = values[i][j] for the action
/// used; at y each module's best action value is `next[i]`. Gating outputs s as given.
fn learner(values: [[f32; 2]; 3], next: [f32; 3], s_row: [f32; 3]) -> Learner {
    let mut q = QTable::zeros(3);
    for i in 0..3 {
        for j in 0..2 {
            // A step of α = 1 from zero sets the output to the error exactly.
            q.learn(i, j, &X, 4, 1.0, values[i][j]);
            q.learn(i, j, &Y, 7, 1.0, next[i]);
        }
    }
    let mut l = Learner::with_table(config(), &tasks(), q);
    for (task, augm) in [(0usize, 0u8), (3, 0b001), (3, 0b000)] {
        let r = (task * 8 + augm as usize) * 3;
        l.gating[r..r + 3].copy_from_slice(&s_row);
    }
    l
}

fn step(task: usize, composite: bool, augm: u8, next_augm: u8, terminated: bool) -> Transition<'static> {
    Transition {
        task,
        composite,
        augm,
        next_augm,
        module: 1,
        actions: [4, 4],
        x: &X,
        reward: -0.025,
        terminated,
        y: &Y,
        next_module: (!terminated).then_some(2),
        counterfactual: None,
    }
}

fn close(a: f32, b: f64, what: &str) {
    assert!((a as f64 - b).abs() < 1e-5, "{what}: {a} vs {b}");
}

#[test]
fn posterior_matches_equation_5_by_hand() {
    let values = [[0.1, 0.2], [0.5, 0.4], [-0.2, 0.0]];
    let next = [0.3, 0.6, 0.45];
    let s = [0.5, -0.2, 0.1];
    let mut l = learner(values, next, s);
    let u = l.update(&step(0, false, 0, 0, false), Phase::One);
    // D = R + max_l q_{sel(t+1)=2}(y, l) = −0.025 + 0.45 (bias 0: elemental).
    let d = -0.025 + 0.45;
    close(u.target[0], d, "D1");
    close(u.target[1], d, "D2");
    let g: Vec<f64> = {
        let e: Vec<f64> = s.iter().map(|&v| (v as f64).exp()).collect();
        let z: f64 = e.iter().sum();
        e.iter().map(|v| v / z).collect()
    };
    let sigma2 = 0.3f64 * 0.3;
    let p: Vec<f64> = values.iter().map(|q| (-((d - q[0] as f64).powi(2) + (d - q[1] as f64).powi(2)) / (2.0 * sigma2)).exp()).collect();
    let z: f64 = (0..3).map(|i| g[i] * p[i]).sum();
    for i in 0..3 {
        close(u.prior[i], g[i], "g");
        close(u.posterior[i], g[i] * p[i] / z, "h");
    }
}

#[test]
fn q_gating_and_bias_updates_follow_equations_8_to_10() {
    let values = [[0.1, 0.2], [0.5, 0.4], [-0.2, 0.0]];
    let next = [0.3, 0.6, 0.45];
    let mut l = learner(values, next, [0.5, -0.2, 0.1]);
    let before = l.clone();
    let u = l.update(&step(0, false, 0, 0, false), Phase::One);
    assert!(u.updated_q && u.updated_gating && !u.updated_bias);
    for i in 0..3 {
        for j in 0..2 {
            // Eq. 8 on a CMAC output: the output moves by α_Q/σ² · h_i · (q_des − q_i).
            let expect = values[i][j] as f64 + 0.5 * u.posterior[i] as f64 * (u.q_des[j] as f64 - values[i][j] as f64);
            close(l.q.q(i, j, &X, 4), expect, "q");
            // Other actions and other inputs are untouched.
            assert_eq!(l.q.q(i, j, &X, 5), before.q.q(i, j, &X, 5));
            assert_eq!(l.q.q(i, j, &Y, 7), before.q.q(i, j, &Y, 7));
        }
        // Eq. 9: s_i += α_g (h_i − g_i).
        let expect = before.gating_outputs(0, 0)[i] as f64 + 0.1 * (u.posterior[i] as f64 - u.prior[i] as f64);
        close(l.gating_outputs(0, 0)[i], expect, "s");
    }

    // A composite task's subtask arrival: bias learns (Eq. 10), Q does not.
    let mut l = learner(values, next, [0.5, -0.2, 0.1]);
    let row = 3 * 8;
    l.bias[row + 0b001] = [0.05, -0.1]; // b(τ, u') used in the target
    l.bias[row] = [0.2, 0.1]; // K(t) = b(τ, u)
    let before = l.clone();
    let u = l.update(&step(3, true, 0b000, 0b001, false), Phase::One);
    assert!(!u.updated_q && u.updated_gating && u.updated_bias);
    assert_eq!(l.q, before.q, "no Q update when augm changes in a composite task");
    for j in 0..2 {
        let d = -0.025 + 0.45 + [0.05, -0.1][j];
        close(u.target[j], d, "D with b(τ, u')");
        close(u.q_des[j], d - [0.2, 0.1][j], "q_des = D − K");
        // Q̂(t) = q_sel(x, a) + b(τ, u); sel = module 1.
        let q_hat = values[1][j] as f64 + [0.2, 0.1][j];
        close(l.bias[row][j], [0.2, 0.1][j] + 0.2 * (d - q_hat), "b");
    }
    assert_eq!(l.bias[row + 0b001], [0.05, -0.1], "only b(τ, u) moves");
}

#[test]
fn composite_steps_that_keep_augm_update_q_but_not_bias() {
    let mut l = learner([[0.1, 0.2], [0.5, 0.4], [-0.2, 0.0]], [0.3, 0.6, 0.45], [0.0; 3]);
    let before = l.clone();
    let u = l.update(&step(3, true, 0b001, 0b001, false), Phase::One);
    assert!(u.updated_q && u.updated_gating && !u.updated_bias);
    assert_ne!(l.q, before.q);
    assert_eq!(l.bias, before.bias);
}

#[test]
fn elemental_arrival_is_an_ordinary_terminal_q_update() {
    let values = [[0.1, 0.2], [0.5, 0.4], [-0.2, 0.0]];
    let mut l = learner(values, [0.3, 0.6, 0.45], [0.0; 3]);
    let mut t = step(0, false, 0b000, 0b001, true);
    t.reward = 0.9;
    let u = l.update(&t, Phase::One);
    // Terminal: D = R, no bootstrap, no bias; Q and gating learn.
    assert_eq!(u.target, [0.9, 0.9]);
    assert!(u.updated_q && u.updated_gating && !u.updated_bias);
    for i in 0..3 {
        let expect = values[i][0] as f64 + 0.5 * u.posterior[i] as f64 * (0.9 - values[i][0] as f64);
        close(l.q.q(i, 0, &X, 4), expect, "q after arrival");
    }
}

#[test]
fn phase_two_freezes_q_and_gates_gating_and_bias_on_arrivals() {
    let base = learner([[0.1, 0.2], [0.5, 0.4], [-0.2, 0.0]], [0.3, 0.6, 0.45], [0.3, 0.0, -0.3]);
    // An ordinary step: nothing learns.
    let mut l = base.clone();
    let u = l.update(&step(3, true, 0b001, 0b001, false), Phase::Two);
    assert!(!u.updated_q && !u.updated_gating && !u.updated_bias);
    assert_eq!(l, base);
    let mut l = base.clone();
    l.update(&step(0, false, 0, 0, false), Phase::Two);
    assert_eq!(l, base, "elemental step without arrival");
    // A composite subtask arrival: gating and bias learn, Q stays.
    let mut l = base.clone();
    let u = l.update(&step(3, true, 0b000, 0b001, false), Phase::Two);
    assert!(!u.updated_q && u.updated_gating && u.updated_bias);
    assert_eq!(l.q, base.q);
    assert_ne!(l.gating, base.gating);
    assert_ne!(l.bias, base.bias);
    // An elemental arrival: gating learns, Q and bias (fixed at 0) do not.
    let mut l = base.clone();
    let u = l.update(&step(0, false, 0b000, 0b001, true), Phase::Two);
    assert!(!u.updated_q && u.updated_gating && !u.updated_bias);
    assert_eq!(l.q, base.q);
    assert!(l.bias.iter().all(|b| *b == [0.0, 0.0]));
}

#[test]
fn a_step_whose_parts_all_stay_changes_nothing() {
    // Every combination of the paper's four rules, task kind, arrival, terminal step and
    // phase: the update's flags are `learning`'s, and when no part learns the update leaves
    // the learner as it was — the engine skips such steps' updates, which must be exact.
    let base = learner([[0.1, 0.2], [0.5, 0.4], [-0.2, 0.0]], [0.3, 0.6, 0.45], [0.3, 0.0, -0.3]);
    let mut skipped = 0;
    for bits in 0..16u32 {
        let mut base = base.clone();
        base.config.rules = Rules {
            q_skips_arrivals: bits & 1 != 0,
            bias_only_at_arrivals: bits & 2 != 0,
            phase2_freezes_q: bits & 4 != 0,
            phase2_arrivals_only: bits & 8 != 0,
        };
        for (task, composite) in [(0, false), (3, true)] {
            for changed in [false, true] {
                for terminated in [false, true] {
                    for phase in [Phase::One, Phase::Two] {
                        let want = base.learning(composite, changed, phase);
                        let mut l = base.clone();
                        let u = l.update(&step(task, composite, 0b000, changed as u8, terminated), phase);
                        assert_eq!((u.updated_q, u.updated_gating, u.updated_bias), (want.q, want.gating, want.bias));
                        if !want.any() {
                            assert_eq!(l, base, "rules {bits:04b}, task {task}, changed {changed}, {phase:?}");
                            skipped += 1;
                        }
                    }
                }
            }
        }
    }
    // The paper's rules skip phase 2's steps between arrivals (of both task kinds).
    assert!(!base.learning(true, false, Phase::Two).any() && !base.learning(false, false, Phase::Two).any());
    assert!(skipped >= 4, "{skipped} combinations learn nothing");
}

#[test]
fn cmac_step_touches_exactly_k_weights_and_moves_the_output_by_alpha_times_error() {
    let mut rng = stream(4, &[]);
    let mut q = QTable::random(1, 0.01, &mut rng);
    let before = q.clone();
    let x: Cells = [5, 600, 3000, 5183];
    let q0 = q.q(0, 1, &x, 3);
    q.learn(0, 1, &x, 3, 0.4, 0.25);
    close(q.q(0, 1, &x, 3), q0 as f64 + 0.4 * 0.25, "output after one step");
    let changed =
        q.as_slice().iter().zip(before.as_slice()).map(|(a, b)| a.0.iter().zip(&b.0).filter(|(u, v)| u != v).count()).sum::<usize>();
    assert_eq!(changed, TILINGS);
}

#[test]
fn two_inputs_share_a_weight_iff_they_share_a_cell() {
    let e = Encoder::new([std::f64::consts::FRAC_PI_4, 7.0 * std::f64::consts::FRAC_PI_4], [-2.356, 2.356]).lanes();
    let mut rng = stream(6, &[]);
    for _ in 0..2000 {
        let x = [
            0.8 + 4.7 * uniform(&mut rng),
            -5.0 + 10.0 * uniform(&mut rng),
            -2.3 + 4.6 * uniform(&mut rng),
            -5.0 + 10.0 * uniform(&mut rng),
        ]
        .map(|v| v as f32);
        // A neighbour at most one cell away along each input.
        let x2: [f32; 4] = std::array::from_fn(|d| x[d] + (uniform(&mut rng) as f32 - 0.5) * if d % 2 == 0 { 0.8 } else { 6.0 });
        let (cx, cy) = (e.cells_one(x), e.cells_one(x2));
        let shared = (0..TILINGS).filter(|&k| cx[k] == cy[k]).count();
        // Learning at x moves the output at x2 by α·err·(shared tilings)/K.
        let mut q = QTable::zeros(1);
        q.learn(0, 0, &cx, 0, 1.0, 1.0);
        close(q.q(0, 0, &cy, 0), shared as f64 / TILINGS as f64, "generalisation to a neighbour");
    }
}

#[test]
fn zero_initial_weights_never_specialise() {
    // With all Q weights equal, every module predicts the same: the posterior equals the
    // prior and the gating never moves (why the SPEC starts Q at small random values).
    let mut l = Learner::with_table(config(), &tasks(), QTable::zeros(3));
    for k in 0..50 {
        let mut t = step(0, false, 0, 0, k % 7 == 0);
        t.reward = if k % 7 == 0 { 0.9 } else { -0.025 };
        let u = l.update(&t, Phase::One);
        for i in 0..3 {
            close(u.posterior[i], u.prior[i] as f64, "posterior = prior");
        }
    }
    assert!(l.gating_outputs(0, 0).iter().all(|&s| s.abs() < 1e-6));
}

#[test]
fn simd_q_evaluation_equals_the_scalar_reference_bit_for_bit() {
    let mut rng = stream(12, &[]);
    let q = QTable::random(6, 0.5, &mut rng);
    let e = Encoder::new([0.785, 5.498], [-2.356, 2.356]);
    for _ in 0..5000 {
        let x = [
            -1.0 + 8.0 * uniform(&mut rng),
            -15.0 + 30.0 * uniform(&mut rng),
            -4.0 + 8.0 * uniform(&mut rng),
            -15.0 + 30.0 * uniform(&mut rng),
        ];
        let cells = e.cells(&x);
        for m in 0..6 {
            for j in 0..2 {
                let (fast, slow) = (q.q_all(m, j, &cells), q.q_all_scalar(m, j, &cells));
                assert_eq!(fast.map(f32::to_bits), slow.map(f32::to_bits));
                for a in 0..11 {
                    assert_eq!(q.q(m, j, &cells, a).to_bits(), slow[a].to_bits());
                }
            }
        }
    }
}

#[test]
fn lane_cmac_coding_equals_the_scalar_coding_bit_for_bit() {
    let e = Encoder::new([0.785, 5.498], [-2.356, 2.356]).lanes();
    let mut rng = stream(13, &[]);
    let mut xs: Vec<[f32; 4]> = (0..20_003)
        .map(|_| {
            [
                -2.0 + 10.0 * uniform(&mut rng),
                -20.0 + 40.0 * uniform(&mut rng),
                -5.0 + 10.0 * uniform(&mut rng),
                -20.0 + 40.0 * uniform(&mut rng),
            ]
            .map(|v| v as f32)
        })
        .collect();
    // Cell edges exactly, and non-finite inputs.
    xs.push([0.329_092_65, 10.0, -10.0, f32::NAN]);
    xs.push([f32::INFINITY, -f32::INFINITY, 1e30, -1e30]);
    let mut batch = vec![[0u32; TILINGS]; xs.len()];
    e.cells_batch(&xs, &mut batch);
    for (x, c) in xs.iter().zip(&batch) {
        assert_eq!(*c, e.cells_one(*x), "{x:?}");
    }
    // And compiled for every instruction set and lane width this CPU has, as the physics is
    // checked.
    for choice in cqlarm::simd::Choice::available() {
        let mut other = vec![[0u32; TILINGS]; xs.len()];
        e.cells_batch_with(choice, &xs, &mut other);
        assert_eq!(other, batch, "{choice}");
    }
}

#[test]
fn max_abs_weight_watches_for_divergence() {
    let mut q = QTable::zeros(2);
    q.learn(1, 1, &X, 3, 1.0, -2.5);
    close(q.max_abs(), 2.5 / TILINGS as f64, "largest |weight|");
    q.learn(0, 0, &Y, 0, 1.0, f32::NAN);
    assert_eq!(q.max_abs(), f32::INFINITY);
}

/// The scalar reference of `learner::softmax`: the maximum folded, `simd::exp` one value at
/// a time, the sum in index order, each value divided by it.
fn softmax_scalar(v: &[f32], beta: f32) -> Vec<f32> {
    let max = v.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    let e: Vec<f32> = v.iter().map(|&z| cqlarm::simd::exp(beta * (z - max))).collect();
    let mut sum = 0.0f32;
    for &x in &e {
        sum += x;
    }
    e.iter().map(|&x| x / sum).collect()
}

/// The scalar reference of `learner::draw`: the first index whose partial sum exceeds u,
/// found with a branch per index; else the last index with mass.
fn draw_scalar(p: &[f32], u: f32) -> usize {
    let mut acc = 0.0f32;
    for (i, &pi) in p.iter().enumerate() {
        acc += pi;
        if u < acc {
            return i;
        }
    }
    p.iter().rposition(|&pi| pi > 0.0).unwrap_or(0)
}

/// Random Q-like values in [−2, 2), some −∞ (`case` % 7 = 0) or with the last tied to the
/// first (`case` % 5 = 0).
fn random_row(n: usize, case: usize, rng: &mut impl rand_core::Rng) -> Vec<f32> {
    let mut v: Vec<f32> = (0..n).map(|_| (4.0 * uniform(rng) - 2.0) as f32).collect();
    if case.is_multiple_of(7) {
        v[case % n] = f32::NEG_INFINITY;
    }
    if case.is_multiple_of(5) && n > 1 {
        v[n - 1] = v[0];
    }
    v
}

/// `got` holds softmax_scalar(v, β) in its first v.len() entries, bit for bit, and 0 after.
fn assert_softmax<const N: usize>(got: &[f32; N], v: &[f32], beta: f32) {
    let want = softmax_scalar(v, beta);
    for (i, g) in got.iter().enumerate() {
        let w = want.get(i).copied().unwrap_or(0.0);
        assert_eq!(g.to_bits(), w.to_bits(), "softmax({v:?}, {beta})[{i}] = {g} vs {w}");
    }
}

#[test]
fn softmax_and_draw_equal_their_scalar_references_bit_for_bit() {
    // Every length a row may have (1–16: the modules' ≤ 8, the 11 actions), β from 0.01 to
    // 1,000 (exponentials that underflow to 0 among them); each draw from the same stream as
    // the reference's.
    let mut rng = stream(11, &[3]);
    for case in 0..20_000 {
        let n = 1 + case % 16;
        let beta = 10f32.powf(-2.0 + 5.0 * uniform(&mut rng) as f32);
        let v = random_row(n, case, &mut rng);
        let got = cqlarm::learner::softmax::<16>(&v, beta);
        assert_softmax(&got, &v, beta);
        let want = softmax_scalar(&v, beta);
        let mut a = rng.clone();
        let u = uniform(&mut rng) as f32;
        assert_eq!(cqlarm::learner::draw(&got[..n], &mut a), draw_scalar(&want, u), "draw from {want:?} at u = {u}");
    }
    // Two rows side by side, in the shapes the learner uses: the prior and the posterior (≤ 8
    // modules, the second row may be shorter) and both joints' actions (11 each).
    for case in 0..5_000 {
        let (a, b) = (random_row(1 + case % 8, case, &mut rng), random_row(1 + (case / 8) % 8, case / 3, &mut rng));
        let [pa, pb] = cqlarm::learner::softmax_each::<2, 8>([&a, &b], 1.0);
        assert_softmax(&pa, &a, 1.0);
        assert_softmax(&pb, &b, 1.0);
        let beta = 10f32.powf(-2.0 + 5.0 * uniform(&mut rng) as f32);
        let (a, b) = (random_row(11, case, &mut rng), random_row(11, case / 3, &mut rng));
        let [pa, pb] = cqlarm::learner::softmax_each::<2, 11>([&a, &b], beta);
        assert_softmax(&pa, &a, beta);
        assert_softmax(&pb, &b, beta);
    }
    // u above the last partial sum (rounding): the last index with mass; and all mass 0.
    let mut one = OneStream(u64::MAX);
    assert_eq!(cqlarm::learner::draw(&[0.5, 0.25, 0.0], &mut one), 1);
    assert_eq!(cqlarm::learner::draw(&[0.0, 0.0], &mut one), 0);
}

#[test]
fn draw_actions_equals_the_scalar_boltzmann_draw() {
    // Eq. 2 the plain way — each joint's Q-values by the scalar CMAC sum, the scalar softmax,
    // the scalar draw, joint 1 first — on a random table at random cells, from one stream.
    let mut rng = stream(12, &[4]);
    let l = Learner::with_table(config(), &tasks(), QTable::random(3, 0.5, &mut rng));
    for case in 0..2_000 {
        let mut x = [0u32; TILINGS];
        for c in &mut x {
            *c = (uniform(&mut rng) * CELLS as f64) as u32;
        }
        let (module, beta) = (case % 3, 10f32.powf(-1.0 + 3.0 * uniform(&mut rng) as f32));
        let mut reference = rng.clone();
        let got = cqlarm::learner::reference::draw_actions(&l, module, &x, beta, &mut rng);
        for (j, &a) in got.iter().enumerate() {
            let p = softmax_scalar(&l.q.q_all_scalar(module, j, &x), beta);
            let u = uniform(&mut reference) as f32;
            assert_eq!(a, draw_scalar(&p, u), "case {case}, joint {j}: {p:?} at u = {u}");
        }
    }
}

#[test]
fn action_draws_of_many_arms_at_once_give_each_arms_own_draw() {
    // `ActionDraws` (the engine's path: up to 8 arms' draws side by side, lane-wise; one arm
    // alone at width 1) against `draw_actions` one arm at a time, each arm with its own
    // stream: batches of every size from 1 to the width, the arms' modules, cells and β
    // random, on a random table.
    action_draws_at::<{ cqlarm::simd::W }>();
    action_draws_at::<1>();
}

fn action_draws_at<const N: usize>() {
    use cqlarm::learner::ActionDraws;
    let mut rng = stream(13, &[5]);
    let l = Learner::with_table(config(), &tasks(), QTable::random(3, 0.5, &mut rng));
    let mut draws = ActionDraws::<N>::default();
    for case in 0..1_000 {
        let arms = 1 + case % N;
        let mut want = Vec::new();
        for arm in 0..arms {
            let mut x = [0u32; TILINGS];
            for c in &mut x {
                *c = (uniform(&mut rng) * CELLS as f64) as u32;
            }
            let (module, beta) = ((case + arm) % 3, 10f32.powf(-1.0 + 3.0 * uniform(&mut rng) as f32));
            let mut own = stream(case as u64, &[arm as u64]);
            want.push(cqlarm::learner::reference::draw_actions(&l, module, &x, beta, &mut own.clone()));
            l.push_actions(&mut draws, module, &x, beta, &mut own);
        }
        assert_eq!(draws.len(), arms);
        assert_eq!(&draws.draw()[..arms], &want[..], "case {case}");
        assert!(draws.is_empty());
    }
    // Rows far from a trained table's: some −∞, ties, β from 0.01 to 1,000 (exponentials
    // that underflow to 0), against the scalar softmax and draw.
    for case in 0..5_000 {
        let mut want = Vec::new();
        for arm in 0..N {
            let beta = 10f32.powf(-2.0 + 5.0 * uniform(&mut rng) as f32);
            let rows = [random_row(11, case + arm, &mut rng), random_row(11, case / 3 + arm, &mut rng)];
            let u = [uniform(&mut rng) as f32, uniform(&mut rng) as f32];
            want.push([0, 1].map(|j| draw_scalar(&softmax_scalar(&rows[j], beta), u[j])));
            let q = [0, 1].map(|j| cqlarm::simd::F32s(std::array::from_fn(|a| rows[j].get(a).copied().unwrap_or(0.0))));
            draws.push(q, beta, u);
        }
        assert_eq!(&draws.draw()[..], &want[..], "case {case}");
    }
}

#[test]
fn lane_wise_softmax_and_draw_equal_the_row_wise_ones_bit_for_bit() {
    // `softmax_lanes` / `draw_lanes` (W rows at once, a row to a lane: the engine's module
    // draws, priors and posteriors of W arms; one row at width 1 for an arm alone) against
    // `softmax` / `draw` row by row: rows of every length 1–11, some −∞ or tied, β from 0.01
    // to 1,000, every probability's bits.
    lane_wise_at::<{ cqlarm::simd::W }>();
    lane_wise_at::<1>();
}

fn lane_wise_at<const W: usize>() {
    use cqlarm::learner::{draw_lanes, softmax_lanes};
    use cqlarm::simd::F32s;
    let mut rng = stream(14, &[6]);
    for case in 0..10_000 {
        let n = 1 + case % 11;
        let rows: Vec<Vec<f32>> = (0..W).map(|s| random_row(n, case + s, &mut rng)).collect();
        let beta = 10f32.powf(-2.0 + 5.0 * uniform(&mut rng) as f32);
        let u: Vec<f32> = (0..W).map(|_| uniform(&mut rng) as f32).collect();
        let mut z: Vec<F32s<W>> = (0..n).map(|i| F32s(std::array::from_fn(|s| rows[s][i]))).collect();
        softmax_lanes(&mut z, F32s::splat(beta));
        let drawn = draw_lanes(&z, F32s(std::array::from_fn(|s| u[s])));
        for s in 0..W {
            let want = cqlarm::learner::softmax::<16>(&rows[s], beta);
            for i in 0..n {
                assert_eq!(z[i].0[s].to_bits(), want[i].to_bits(), "case {case}, row {s}, entry {i}");
            }
            assert_eq!(drawn[s], draw_scalar(&want[..n], u[s]), "case {case}, row {s}");
        }
    }
}

/// A stream that always gives the same word (`u64::MAX`: u just below 1).
struct OneStream(u64);

impl rand_core::TryRng for OneStream {
    type Error = std::convert::Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Self::Error> {
        Ok(self.0 as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Self::Error> {
        Ok(self.0)
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Self::Error> {
        dst.fill(0xff);
        Ok(())
    }
}

/// Property (SPEC §4, step 1): under the `stage` selection rule sel(t+1) is sel(t) while the
/// bits stay, with no draw from the stream; when they change it is `draw_module`'s draw from
/// g(τ, u'), the same draw as under `step`. Under `step` every step draws.
#[test]
fn the_stage_rule_holds_the_module_through_a_stage_and_draws_at_each_arrival() {
    use cqlarm::learner::Selection;
    let mut l = learner([[0.0; 2]; 3], [0.0; 3], [0.0, 3.0, -1.0]);
    for selection in [Selection::Step, Selection::Stage] {
        l.config.selection = selection;
        for module in 0..3 {
            let (mut a, mut b) = (stream(5, &[module as u64]), stream(5, &[module as u64]));
            // Within stage 000 of C1.
            let held = l.next_module(3, 0b000, module, 0b000, &mut a);
            if selection == Selection::Stage {
                assert_eq!(held, module);
                assert_eq!(a, b, "a held module draws nothing");
            } else {
                assert_eq!(held, l.draw_module(3, 0b000, &mut b));
                assert_eq!(a, b);
            }
            // The arrival at D1: a draw from g(C1, 001) under either rule.
            let (mut a, mut b) = (stream(6, &[module as u64]), stream(6, &[module as u64]));
            assert_eq!(l.next_module(3, 0b000, module, 0b001, &mut a), l.draw_module(3, 0b001, &mut b));
            assert_eq!(a, b);
        }
    }
    // Over many draws g(C1, 000) puts most mass on module 1 (s = 3): the draws are real.
    let mut r = stream(7, &[]);
    let ones = (0..1000).filter(|_| l.next_module(3, 0b001, 0, 0b000, &mut r) == 1).count();
    assert!(ones > 800, "{ones}");
}

/// A reward machine's counterfactual update (CRM) by hand: one step of C1 at its second
/// stage (module 2, D3, in control) in which the hand entered D2, with α_Q/σ² = 0.5 and
/// weights zero but module k's best value at y, next[k]. Module 1 (D2) learns the entry's
/// payoff as a terminal target; modules 0 and 2 the step's payoff plus their own best value
/// at y; a collision ends every module's episode with the step's payoff. The module in
/// control of each (task, stage) is its subtask's destination, in every phase.
#[test]
fn a_reward_machine_step_updates_every_module_with_its_own_payoff_and_end() {
    let config = LearnerConfig { architecture: Architecture::RewardMachine, ..config() };
    let next = [0.3, 0.6, 0.45];
    let fresh = || {
        let mut q = QTable::zeros(3);
        for (i, &v) in next.iter().enumerate() {
            for j in 0..2 {
                q.learn(i, j, &Y, 7, 1.0, v);
            }
        }
        Learner::with_table(config.clone(), &tasks(), q)
    };
    let (entry, moving) = (0.9, -0.025);
    let mut t = step(3, true, 0b001, 0b001, false);
    t.module = 2;
    t.next_module = Some(2);
    t.counterfactual = Some(Counterfactual { collided: false, labels: 0b010, entry, moving });
    let mut l = fresh();
    let u = l.update(&t, Phase::One);
    assert!(u.updated_q && !u.updated_gating && !u.updated_bias);
    for (k, want) in [(0, moving + next[0]), (1, entry), (2, moving + next[2])] {
        for j in 0..2 {
            close(l.q.q(k, j, &X, 4), 0.5 * want as f64, &format!("module {k} joint {j}"));
        }
    }
    close(u.target[0], (moving + next[2]) as f64, "the reported target is the module in control's");

    t.counterfactual = Some(Counterfactual { collided: true, labels: 0b010, entry, moving });
    t.reward = -0.2;
    let mut l = fresh();
    l.update(&t, Phase::One);
    for k in 0..3 {
        close(l.q.q(k, 0, &X, 4), 0.5 * -0.2, &format!("module {k} after a collision"));
    }

    // Phase 2 freezes the Q-modules under the paper's rules, and nothing else learns.
    assert!(!l.learning(true, false, Phase::Two).any());
    assert!(l.learning(true, true, Phase::One).q);
    let mut rng = stream(1, &[]);
    for (ti, task) in tasks().iter().enumerate() {
        for (u, &dest) in task.stage_augms().into_iter().zip(&task.stages) {
            assert_eq!(l.greedy_module(ti, u), dest as usize, "{} at bits {u:03b}", task.name);
            assert_eq!(l.draw_module(ti, u, &mut rng), dest as usize);
        }
    }
    // A finished composite's bits (C1 after D3: 101) act under its last stage's module.
    assert_eq!(l.greedy_module(3, 0b101), 2);
    assert!(l.gating.is_empty() && l.bias.is_empty());
}
