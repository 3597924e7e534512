//! The rules adapter: a lane's trial started, observed and stepped by the code training runs
//! ([`TrialRules`], [`LaneKernel`], the sampler, the sensing).

use super::*;
use crate::arm::code;
use crate::arm::lanes::ArmBatch;
use crate::arm::sampler;
use crate::engine::observe;
use crate::engine::rollout::park;

/// Starts lane `lane`'s next trial: its task drawn, its start state in `batch` lane `k`;
/// returns its observation.
pub(super) fn start(rules: &Rules, lane: &mut Lane, batch: &mut ArmBatch, k: usize) -> Result<[f32; OBS], EnvError> {
    let task = lane.choice.draw(&mut lane.rng) as usize;
    let first = rules.trial.tasks[task].stages[0];
    let z = sampler::start_state(&mut lane.rng, &rules.arm, &rules.world, first)?;
    Ok(begin(rules, lane, batch, k, task, z))
}

/// Starts a trial of task `task` on `lane` at state `z` (in `batch` lane `k`); returns its
/// observation.
pub(super) fn begin(rules: &Rules, lane: &mut Lane, batch: &mut ArmBatch, k: usize, task: usize, z: [f64; 4]) -> [f32; OBS] {
    batch.set_state(k, z.map(|v| v as f32));
    lane.trial = Trial::new(task, 0);
    lane.status = Status::Running;
    lane.trials += 1;
    observation(rules, lane, batch.state(k))
}

/// A reset's outputs for lane `i`: its start observation, reward 0, neither terminated nor
/// truncated, no event.
pub(super) fn write_start(out: &mut Out<'_>, i: usize, obs: &[f32; OBS], trial: &Trial) {
    out.obs[i * OBS..(i + 1) * OBS].copy_from_slice(obs);
    out.reward[i] = 0.0;
    out.terminated[i] = false;
    out.truncated[i] = false;
    out.info.set(i, code::NONE, trial, false, 0);
}

/// The observation row of `lane` at true state `z`: sensed (its noise drawn from the lane's
/// stream), bounded, then the task one-hot and the bits.
pub(super) fn observation(rules: &Rules, lane: &mut Lane, z: [f32; 4]) -> [f32; OBS] {
    let x = observe(z, rules.noise, &mut lane.rng);
    let mut row = [0.0; OBS];
    for (j, v) in x.into_iter().enumerate() {
        let bound = if j % 2 == 0 { ANGLE_BOUND } else { SPEED_BOUND };
        row[j] = if v.is_finite() { v.clamp(-bound, bound) } else { 0.0 };
    }
    row[4 + lane.trial.task] = 1.0;
    for b in 0..3 {
        row[4 + TASKS + b] = f32::from((lane.trial.augm >> b) & 1);
    }
    row
}

/// The task (its index in [`task_list`]) and the bits u of an observation row as
/// [`VecEnv`] writes it; refuses a row whose one-hot is not a single 1 among 0s, whose bits
/// are not 0 or 1, or whose sensed values are not finite (naming what is wrong).
pub fn row_task_and_bits(row: &[f32]) -> Result<(usize, u8), &'static str> {
    if row.len() != OBS {
        return Err("not a row of OBS values");
    }
    let one_hot = &row[4..4 + TASKS];
    if one_hot.iter().any(|&v| v != 0.0 && v != 1.0) || one_hot.iter().filter(|&&v| v == 1.0).count() != 1 {
        return Err("the task one-hot is not a single 1 among 0s");
    }
    let task = one_hot.iter().position(|&v| v == 1.0).expect("one 1");
    let bits = &row[4 + TASKS..];
    if bits.iter().any(|&v| v != 0.0 && v != 1.0) {
        return Err("the bits u are not 0 or 1");
    }
    if row[..4].iter().any(|v| !v.is_finite()) {
        return Err("a sensed value is not finite");
    }
    Ok((task, bits.iter().enumerate().fold(0u8, |u, (b, &v)| u | (u8::from(v == 1.0) << b))))
}

/// One period of a shard's lanes: command (or park) every lane, the kernel, then each lane's
/// step, outputs and autoreset.
pub(super) fn step_shard(rules: &Rules, shard: &mut Shard, actions: &[i64], mut out: Out<'_>) -> Result<(), EnvError> {
    let Shard { batch, lanes } = shard;
    // A finished lane under NEXT_STEP restarts now and does not move: it is parked for the
    // period and its start state put back after.
    let mut restarts: Vec<(usize, [f32; 4])> = Vec::new();
    for (k, lane) in lanes.iter_mut().enumerate() {
        if lane.status == Status::Finished {
            let obs = start(rules, lane, batch, k)?;
            out.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs);
            restarts.push((k, batch.state(k)));
            park(batch, k);
        } else {
            lane.trial.actions = [actions[2 * k] as usize, actions[2 * k + 1] as usize];
            rules.trial.command(batch, k, &lane.trial);
        }
    }
    rules.kernel.step(batch);
    let mut restarted = restarts.iter().peekable();
    for (k, lane) in lanes.iter_mut().enumerate() {
        if let Some(&(_, z)) = restarted.next_if(|(r, _)| *r == k) {
            batch.set_state(k, z);
            out.reward[k] = 0.0;
            out.terminated[k] = false;
            out.truncated[k] = false;
            out.info.set(k, code::NONE, &lane.trial, false, 0);
            continue;
        }
        let step = rules.trial.step(batch, k, &mut lane.trial);
        lane.trial.augm = step.outcome.augm;
        let obs = observation(rules, lane, batch.state(k));
        out.reward[k] = step.reward;
        out.terminated[k] = step.outcome.terminated;
        out.truncated[k] = step.outcome.truncated;
        let event = batch.event[k];
        let ends = step.outcome.ends_trial();
        match rules.autoreset {
            Autoreset::SameStep => {
                let row = k * OBS..(k + 1) * OBS;
                out.final_mask[k] = ends;
                if ends {
                    out.final_obs[row.clone()].copy_from_slice(&obs);
                    out.final_info.set(k, event, &lane.trial, step.outcome.success, step.labels);
                    let obs = start(rules, lane, batch, k)?;
                    out.obs[row].copy_from_slice(&obs);
                    out.info.set(k, code::NONE, &lane.trial, false, 0);
                } else {
                    out.final_obs[row].fill(0.0);
                    out.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs);
                    out.info.set(k, event, &lane.trial, false, step.labels);
                }
            }
            _ => {
                out.obs[k * OBS..(k + 1) * OBS].copy_from_slice(&obs);
                out.info.set(k, event, &lane.trial, step.outcome.success, step.labels);
                if ends {
                    lane.status = Status::Finished;
                }
            }
        }
    }
    Ok(())
}
