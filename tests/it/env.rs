//! The batched environment of the Python face (`cqlarm::env`, SPEC §10): the same actions give
//! bit-identical states, payoffs and ends to the training's rollout loop; a lane depends only
//! on its seed, task and actions; the autoreset modes keep gymnasium's contract.

use cqlarm::arm::lanes::ArmBatch;
use cqlarm::arm::sampler::NoFreeStart;
use cqlarm::engine::rollout::{self, Lanes, Policy, Step, Trial, TrialRules};
use cqlarm::env::{task_list, Autoreset, Buffers, EnvError, TaskChoice, VecEnv, OBS, TASKS};
use cqlarm::experiment::{Experiment, Scale};
use cqlarm::rng::stream;
use cqlarm::tasks;
use rand_core::Rng;

fn experiment(noise: f32) -> Experiment {
    let mut e = Experiment::baseline(Scale::Quick);
    e.learner.sensor_noise = noise;
    e
}

/// Random actions for `n` lanes × `steps` periods, lane i's from a fixed stream of its own
/// (so that they do not depend on `n`).
fn actions(n: usize, steps: usize, seed: u64) -> Vec<Vec<i64>> {
    let mut r: Vec<_> = (0..n as u64).map(|i| stream(seed, &[77, i])).collect();
    (0..steps).map(|_| (0..2 * n).map(|k| (r[k / 2].next_u64() % 11) as i64).collect()).collect()
}

fn task(name: &str) -> u8 {
    task_list().iter().position(|t| t.name == name).unwrap() as u8
}

/// Replays one trial's actions through `rollout::period`, recording each step and the state after it.
struct Replay {
    start: Option<([f32; 4], usize)>,
    actions: Vec<[usize; 2]>,
    t: usize,
    log: Vec<(Step, [f32; 4])>,
}

impl Policy for Replay {
    type Error = NoFreeStart;
    fn start(&mut self, lane: usize, batch: &mut ArmBatch) -> Result<Option<Trial>, NoFreeStart> {
        Ok(self.start.take().map(|(z, task)| {
            batch.set_state(lane, z);
            Trial::new(task, 0)
        }))
    }
    fn choose(&mut self, trials: &mut [Option<Trial>]) -> Result<(), NoFreeStart> {
        if let Some(t) = trials[0].as_mut() {
            t.actions = self.actions[self.t];
        }
        Ok(())
    }
    fn after(&mut self, _: &mut [Option<Trial>], steps: &[Option<Step>], batch: &ArmBatch) -> Result<(), NoFreeStart> {
        if let Some(s) = steps[0] {
            self.log.push((s, batch.state(0)));
            self.t += 1;
        }
        Ok(())
    }
}

/// A step as logged: the payoff, terminated, truncated and the state after it.
type Logged = (f32, bool, bool, [f32; 4]);

#[test]
fn the_same_actions_give_the_rollouts_states_payoffs_and_ends_bit_for_bit() {
    let exp = experiment(0.0);
    let n = 40;
    // Every task of the list, on lanes of their own, under DISABLED so that each lane runs one trial.
    let mut env = VecEnv::new(&exp, n, TaskChoice::Fixed(0), Autoreset::Disabled, 2).unwrap();
    env.set_task(None, |i| TaskChoice::Fixed((i % TASKS) as u8)).unwrap();
    let mut b = Buffers::new(n);
    let seeds: Vec<u64> = (0..n as u64).map(|i| 500 + i).collect();
    env.reset(Some(&seeds), None, b.out()).unwrap();
    let starts: Vec<[f32; 4]> = (0..n).map(|i| env.state(i)).collect();
    let acts = actions(n, 400, 1);
    let mut logs: Vec<Vec<Logged>> = vec![Vec::new(); n];
    let mut live = vec![true; n];
    for a in &acts {
        if !live.iter().any(|&l| l) {
            break;
        }
        // Finished lanes are reset (their new trial is not compared) so that the batch can step.
        let mask: Vec<bool> = live.iter().map(|l| !l).collect();
        env.reset(None, Some(&mask), b.out()).unwrap();
        env.step(a, b.out()).unwrap();
        for i in 0..n {
            if !live[i] {
                continue;
            }
            logs[i].push((b.reward[i], b.terminated[i], b.truncated[i], env.state(i)));
            live[i] = !(b.terminated[i] || b.truncated[i]);
        }
    }
    assert!(live.iter().all(|l| !l), "every trial ends within 400 steps");
    let mut exp15 = exp.clone();
    exp15.composite = tasks::all_composites();
    let rules = TrialRules::new(&exp15);
    let kernel = cqlarm::arm::lanes::LaneKernel::new(&exp.arm, Some(&exp.world));
    let mut ends = [0usize; 3];
    for i in 0..n {
        let mut replay = Replay {
            start: Some((starts[i], i % TASKS)),
            actions: acts.iter().map(|a| [a[2 * i] as usize, a[2 * i + 1] as usize]).collect(),
            t: 0,
            log: Vec::new(),
        };
        let (mut batch, mut lanes) = (ArmBatch::new(1), Lanes::new(1));
        while rollout::period(&rules, &kernel, &mut batch, &mut lanes, &mut replay).unwrap() {}
        let want: Vec<_> = replay.log.iter().map(|(s, z)| (s.reward, s.outcome.terminated, s.outcome.truncated, *z)).collect();
        assert_eq!(logs[i].len(), want.len(), "lane {i}: trial length");
        for (k, (got, want)) in logs[i].iter().zip(&want).enumerate() {
            assert_eq!(got.0.to_bits(), want.0.to_bits(), "lane {i} step {k}: reward");
            assert_eq!((got.1, got.2), (want.1, want.2), "lane {i} step {k}: ends");
            assert_eq!(got.3.map(f32::to_bits), want.3.map(f32::to_bits), "lane {i} step {k}: state");
        }
        let (_, term, trunc, _) = *logs[i].last().unwrap();
        ends[if trunc {
            2
        } else if term && replay.log.last().unwrap().0.outcome.success {
            0
        } else {
            1
        }] += 1;
    }
    // Random actions collide or time out; the comparison covers both ends.
    assert!(ends[1] > 0 && ends[2] + ends[0] > 0, "ends (success, collision, timeout): {ends:?}");
}

/// Runs `n` NEXT_STEP lanes seeded 900 + i for `steps` periods and returns every output row of lane 0..k.
fn trajectories(n: usize, threads: usize, noise: f32, steps: usize, keep: usize) -> Vec<Vec<u32>> {
    let exp = experiment(noise);
    let mut env = VecEnv::new(&exp, n, TaskChoice::sampled(&[1.0; TASKS]).unwrap(), Autoreset::NextStep, threads).unwrap();
    let mut b = Buffers::new(n);
    let seeds: Vec<u64> = (0..n as u64).map(|i| 900 + i).collect();
    env.reset(Some(&seeds), None, b.out()).unwrap();
    let mut rows = vec![Vec::new(); keep];
    for a in &actions(n, steps, 2) {
        env.step(a, b.out()).unwrap();
        for (i, r) in rows.iter_mut().enumerate() {
            r.extend(b.row(i).iter().map(|v| v.to_bits()));
            r.extend([b.reward[i].to_bits(), b.terminated[i] as u32, b.truncated[i] as u32, b.event[i] as u32, b.task[i] as u32]);
        }
    }
    rows
}

#[test]
fn a_lane_depends_only_on_its_seed_and_actions_not_on_the_batch_or_threads() {
    for noise in [0.0, 0.125] {
        let alone = trajectories(3, 1, noise, 300, 3);
        let wide = trajectories(1000, 2, noise, 300, 3);
        let threads = trajectories(1000, 7, noise, 300, 3);
        assert!(alone == wide, "noise {noise}: 3 envs and 1,000 envs differ");
        assert!(alone == threads, "noise {noise}: 2 and 7 threads differ");
        assert_ne!(alone[0], alone[1], "different seeds give different trajectories");
    }
}

#[test]
fn same_step_autoreset_returns_what_next_step_does_one_step_sooner() {
    let exp = experiment(0.125);
    let mut finals = 0;
    for seed in 0..24u64 {
        let one = |mode| {
            let mut env = VecEnv::new(&exp, 1, TaskChoice::sampled(&[1.0; TASKS]).unwrap(), mode, 1).unwrap();
            let mut b = Buffers::new(1);
            env.reset(Some(&[seed]), None, b.out()).unwrap();
            (env, b)
        };
        let (mut next, mut bn) = one(Autoreset::NextStep);
        let (mut same, mut bs) = one(Autoreset::SameStep);
        assert_eq!(bn.obs, bs.obs);
        let acts = actions(1, 400, seed);
        // NEXT_STEP's steps: (action, outputs after); a reset step ignores its action.
        let mut steps = Vec::new();
        for a in &acts {
            next.step(a, bn.out()).unwrap();
            steps.push(bn.clone());
        }
        let mut k = 0;
        while k < steps.len() {
            let was_reset = k > 0 && (steps[k - 1].terminated[0] || steps[k - 1].truncated[0]);
            if was_reset {
                // The reset step: no move, reward 0, neither end, no event.
                let r = &steps[k];
                assert_eq!((r.reward[0], r.terminated[0], r.truncated[0], r.event[0]), (0.0, false, false, 0));
                k += 1;
                continue;
            }
            same.step(&acts[k], bs.out()).unwrap();
            let r = &steps[k];
            assert_eq!(
                (bs.reward[0].to_bits(), bs.terminated[0], bs.truncated[0]),
                (r.reward[0].to_bits(), r.terminated[0], r.truncated[0]),
                "seed {seed} step {k}"
            );
            let ended = r.terminated[0] || r.truncated[0];
            assert_eq!(bs.final_mask[0], ended);
            if ended {
                finals += 1;
                assert_eq!(bs.final_obs, r.obs, "seed {seed} step {k}: the final observation");
                assert_eq!((bs.final_event[0], bs.final_success[0], bs.final_task[0]), (r.event[0], r.success[0], r.task[0]));
                if let Some(after) = steps.get(k + 1) {
                    assert_eq!(bs.obs, after.obs, "seed {seed} step {k}: the start observation, a step sooner");
                    assert_eq!(bs.task, after.task);
                }
            } else {
                assert_eq!(bs.obs, r.obs, "seed {seed} step {k}");
                assert_eq!(bs.event, r.event);
                assert!(bs.final_obs.iter().all(|&v| v == 0.0));
            }
            k += 1;
        }
    }
    assert!(finals > 24, "trials ended: {finals}");
}

#[test]
fn disabled_autoreset_refuses_a_finished_lane_until_it_is_reset() {
    let exp = experiment(0.0);
    let n = 8;
    let mut env = VecEnv::new(&exp, n, TaskChoice::Fixed(task("T2")), Autoreset::Disabled, 2).unwrap();
    let mut b = Buffers::new(n);
    assert!(matches!(env.step(&vec![0; 2 * n], b.out()), Err(EnvError::NotReset { lane: 0 })));
    env.reset(Some(&(0..n as u64).collect::<Vec<_>>()), None, b.out()).unwrap();
    let acts = actions(n, 200, 9);
    let mut finished = None;
    for a in &acts {
        let before: Vec<[f32; 4]> = (0..n).map(|i| env.state(i)).collect();
        match env.step(a, b.out()) {
            Ok(()) => {
                if let Some(i) = (0..n).find(|&i| b.terminated[i] || b.truncated[i]) {
                    finished = Some(i);
                    break;
                }
            }
            Err(e) => panic!("{e} (states {before:?})"),
        }
    }
    let i = finished.expect("a random trial ends within 200 steps");
    let kept: Vec<[f32; 4]> = (0..n).map(|k| env.state(k)).collect();
    let err = env.step(&acts[0], b.out()).unwrap_err();
    assert!(matches!(err, EnvError::Finished { lane } if lane == i), "{err}");
    assert_eq!(kept, (0..n).map(|k| env.state(k)).collect::<Vec<_>>(), "a refused step moves nothing");
    let obs_before = b.obs.clone();
    let mask: Vec<bool> = (0..n).map(|k| k == i).collect();
    env.reset(None, Some(&mask), b.out()).unwrap();
    for k in (0..n).filter(|&k| k != i) {
        assert_eq!(b.row(k), &obs_before[k * OBS..(k + 1) * OBS], "a lane outside the mask keeps its observation");
        assert_eq!(env.state(k), kept[k]);
    }
    assert_ne!(env.state(i), kept[i], "the masked lane starts a new trial");
    assert_eq!(b.stage[i], 0);
    env.step(&acts[1], b.out()).unwrap();
}

#[test]
fn observations_are_bounded_and_encode_the_task_and_bits() {
    let exp = experiment(0.125);
    let n = 256;
    let mut env = VecEnv::new(&exp, n, TaskChoice::sampled(&[1.0; TASKS]).unwrap(), Autoreset::SameStep, 2).unwrap();
    let mut b = Buffers::new(n);
    env.reset(Some(&(0..n as u64).collect::<Vec<_>>()), None, b.out()).unwrap();
    let mut seen_tasks = [false; TASKS];
    let mut stages = 0;
    for a in actions(n, 300, 4) {
        env.step(&a, b.out()).unwrap();
        for i in 0..n {
            let row = b.row(i);
            assert!(row[..4].iter().all(|v| v.is_finite()));
            let hot: Vec<usize> = (0..TASKS).filter(|&t| row[4 + t] == 1.0).collect();
            assert_eq!(hot, vec![b.task[i] as usize]);
            assert!(row[4..4 + TASKS].iter().all(|&v| v == 0.0 || v == 1.0));
            let bits = (0..3).map(|k| (row[4 + TASKS + k] as u8) << k).sum::<u8>();
            assert_eq!(bits, env.augm(i));
            assert_eq!(bits.count_ones() as u8, b.stage[i]);
            seen_tasks[b.task[i] as usize] = true;
            stages += (b.stage[i] > 0) as usize;
        }
    }
    assert!(seen_tasks.iter().all(|&s| s), "the sampler draws every task: {seen_tasks:?}");
    let _ = stages;
}

#[test]
fn bad_arguments_are_refused_with_a_message() {
    let exp = experiment(0.0);
    assert!(VecEnv::new(&exp, 0, TaskChoice::Fixed(0), Autoreset::NextStep, 1).is_err());
    assert!(VecEnv::new(&exp, 4, TaskChoice::Fixed(15), Autoreset::NextStep, 1).is_err());
    assert!(TaskChoice::sampled(&[0.0; TASKS]).is_err());
    assert!(TaskChoice::sampled(&[1.0; 3]).is_err());
    assert!(TaskChoice::sampled(&[f64::NAN; TASKS]).is_err());
    let mut env = VecEnv::new(&exp, 4, TaskChoice::Fixed(0), Autoreset::NextStep, 1).unwrap();
    let mut b = Buffers::new(4);
    env.reset(Some(&[1, 2, 3, 4]), None, b.out()).unwrap();
    let e = env.step(&[0, 0, 0, 0, 0, 0, 0, 11], b.out()).unwrap_err().to_string();
    assert!(e.contains("env 3") && e.contains("11"), "{e}");
    assert!(env.step(&[0; 6], b.out()).is_err());
    assert!(env.reset(Some(&[1, 2]), None, b.out()).is_err());
    assert!(env.reset(None, Some(&[true]), b.out()).is_err());
    assert!(env.step(&[0; 8], Buffers::new(3).out()).is_err());
}

/// Property (`render_mode="rgb_array"`): a lane's frame depends only on that lane (the same
/// seed and actions in a batch of 1 and of 5 give the same bytes), shows its motion (a frame
/// changes as the arm moves), and its trail starts again with each trial (after a reset the
/// frame is a fresh env's).
#[test]
fn a_lanes_frame_depends_on_that_lane_and_its_trail_on_its_trial() {
    use cqlarm::env::Frames;
    use cqlarm::render::Style;
    let exp = experiment(0.0);
    let style = Style { size: [80, 64], ..Style::default() };
    let frame = |frames: &mut Frames, env: &VecEnv, i: usize| {
        let mut out = vec![0u8; 80 * 64 * 3];
        frames.rgb(env, i, &mut out);
        out
    };
    let run = |n: usize, steps: usize| {
        let mut env = VecEnv::new(&exp, n, TaskChoice::Fixed(task("C1")), Autoreset::Disabled, 1).unwrap();
        let mut buffers = Buffers::new(n);
        let seeds: Vec<u64> = (0..n as u64).map(|i| if i == 0 { 11 } else { 100 + i }).collect();
        env.reset(Some(&seeds), None, buffers.out()).unwrap();
        let mut frames = Frames::new(&env, style.clone()).unwrap();
        let mut shown = vec![frame(&mut frames, &env, 0)];
        for _ in 0..steps {
            env.step(&vec![10; 2 * n], buffers.out()).unwrap();
            shown.push(frame(&mut frames, &env, 0));
        }
        (env, frames, buffers, shown)
    };
    let (_, _, _, alone) = run(1, 3);
    let (mut env, mut frames, mut buffers, crowd) = run(5, 3);
    assert_eq!(alone, crowd, "lane 0's frames are the same alone and among others");
    assert_ne!(alone[0], alone[3], "the frame changes as the arm moves");
    env.reset(Some(&[11, 101, 102, 103, 104]), None, buffers.out()).unwrap();
    assert_eq!(frame(&mut frames, &env, 0), alone[0], "after a reset the trail is the new trial's");
}

/// Property: an environment restored from a snapshot taken mid-run continues as the original
/// does, bit for bit, under the same actions (through autoresets, with sensor noise and a
/// task sampler: the streams and the choice travel); a snapshot for another number of envs,
/// another experiment or another autoreset mode is refused and changes nothing.
#[test]
fn a_restored_snapshot_continues_bit_for_bit() {
    let exp = experiment(0.05);
    let n = 37;
    let weights: Vec<f64> = (0..TASKS).map(|t| if t < 6 { 1.0 + t as f64 } else { 0.0 }).collect();
    let choice = TaskChoice::sampled(&weights).unwrap();
    let mut a = VecEnv::new(&exp, n, choice, Autoreset::NextStep, 2).unwrap();
    let mut b = VecEnv::new(&exp, n, TaskChoice::Fixed(0), Autoreset::NextStep, 1).unwrap();
    let (mut ba, mut bb) = (Buffers::new(n), Buffers::new(n));
    a.reset(Some(&(100..100 + n as u64).collect::<Vec<_>>()), None, ba.out()).unwrap();
    let acts = actions(n, 400, 3);
    for act in &acts[..50] {
        a.step(act, ba.out()).unwrap();
    }
    let snap = a.snapshot();
    let json = serde_json::to_string(&snap).unwrap();
    b.restore(&serde_json::from_str(&json).unwrap()).unwrap();
    let mut ends = 0;
    for act in &acts[50..] {
        a.step(act, ba.out()).unwrap();
        b.step(act, bb.out()).unwrap();
        let bits =
            |x: &Buffers| (x.obs.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), x.reward.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
        assert_eq!(bits(&ba), bits(&bb));
        assert_eq!((&ba.terminated, &ba.truncated, &ba.task, &ba.stage), (&bb.terminated, &bb.truncated, &bb.task, &bb.stage));
        ends += ba.terminated.iter().chain(&ba.truncated).filter(|&&e| e).count();
    }
    assert!(ends > n, "the run crosses many ends, so autoreset and the sampler are exercised ({ends})");
    let mut small = VecEnv::new(&exp, n - 1, TaskChoice::Fixed(0), Autoreset::NextStep, 1).unwrap();
    let before = small.snapshot();
    let err = small.restore(&snap).unwrap_err().to_string();
    assert!(err.contains("a state of 37 envs, for 36 envs"), "{err}");
    assert_eq!(small.snapshot(), before);
    // A state knows the rules it ran under: another experiment or autoreset mode is refused.
    let mut quiet = VecEnv::new(&experiment(0.0), n, TaskChoice::Fixed(0), Autoreset::NextStep, 1).unwrap();
    let err = quiet.restore(&snap).unwrap_err().to_string();
    assert_eq!(err, "a state of another experiment: its sensor_noise is 0.05, this environment's 0.0");
    let mut disabled = VecEnv::new(&exp, n, TaskChoice::Fixed(0), Autoreset::Disabled, 1).unwrap();
    let err = disabled.restore(&snap).unwrap_err().to_string();
    assert_eq!(err, "a state of autoreset mode NextStep, for an environment of mode Disabled");
}
