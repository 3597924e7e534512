//! A trained learner as a policy for an outside loop (`cqlarm::agent`): driven through the
//! batched environment from the held-out starts, it runs `cqlarm eval`'s trials.

use cqlarm::agent::{Agent, AgentError, Choice};
use cqlarm::engine::eval::evaluate_task_cpu;
use cqlarm::env::{task_list, Autoreset, Buffers, TaskChoice, VecEnv, OBS};
use cqlarm::rundir::RunDir;

use crate::common::{scratch, trained};

/// Per trial, its success and its steps, from an `Agent` stepping `VecEnv` lanes reset to
/// held-out starts 0..n of `task`.
fn outside_loop(agent: &mut Agent, task: &str, n: usize) -> Vec<(bool, usize)> {
    let t = task_list().iter().position(|x| x.name == task).unwrap() as u8;
    let mut envs = VecEnv::new(agent.experiment(), n, TaskChoice::Fixed(t), Autoreset::NextStep, 2).unwrap();
    let mut b = Buffers::new(n);
    envs.reset_held_out(0, None, b.out()).unwrap();
    let mut done: Vec<Option<(bool, usize)>> = vec![None; n];
    let (mut actions, mut modules) = (vec![0; 2 * n], vec![0; n]);
    let mut steps = 0;
    while done.iter().any(Option::is_none) {
        agent.act(&b.obs, Choice::Greedy, &mut actions, &mut modules).unwrap();
        envs.step(&actions, b.out()).unwrap();
        steps += 1;
        for (i, d) in done.iter_mut().enumerate() {
            if d.is_none() && (b.terminated[i] || b.truncated[i]) {
                *d = Some((b.success[i], steps));
            }
        }
    }
    done.into_iter().map(Option::unwrap).collect()
}

/// Per trial, its success and its steps, as greedy evaluation runs it.
fn eval_trials(run: &std::path::Path, task: &str) -> Vec<(bool, usize)> {
    let dir = RunDir::open(run);
    let exp = dir.read_manifest().unwrap().experiment;
    let (r, _) = dir.read_checkpoint(&exp).unwrap();
    let ti = exp.tasks().iter().position(|t| t.name == task).unwrap();
    let e = evaluate_task_cpu(&exp, &r.learner, ti, exp.eval_starts).unwrap();
    e.succeeded.iter().zip(&e.controls).map(|(&s, c)| (s, c.len())).collect()
}

/// Property: the agent's greedy actions, stepped through the environment from the held-out
/// starts, give every one of greedy evaluation's 40 trials the same success and the same
/// number of steps — without sensor noise and with it (σ 0.05: the environment's noise is
/// eval's stream) — on tasks where the learner succeeds on some starts but not all.
#[test]
fn an_outside_loop_runs_evals_trials() {
    for (noise, tasks) in [("0", ["T1", "C1"]), ("0.05", ["T1", "C2"])] {
        let dir = scratch("agent", &format!("eval-{noise}"));
        let run = trained(&dir, &["--set", &format!("learner.sensor_noise={noise}")]);
        let mut agent = Agent::load(&run, 0).unwrap();
        for task in tasks {
            let ours = outside_loop(&mut agent, task, 40);
            let eval = eval_trials(&run, task);
            let successes = eval.iter().filter(|t| t.0).count();
            assert!(successes > 0 && successes < 40, "σ {noise}, {task}: some starts succeed, not all ({successes}/40)");
            assert_eq!(ours, eval, "σ {noise}, {task}: the outside loop's trials differ from eval's");
        }
    }
}

/// Property: the soft-max choice draws from the learner's distributions — at the checkpoint's
/// β the actions differ from the greedy ones on some rows yet agree with them on most (β 200
/// puts most of the mass on the argmax), the same seed draws the same actions, and every
/// action and module is in range.
#[test]
fn soft_max_actions_are_drawn_and_seeded() {
    let dir = scratch("agent", "softmax");
    let run = trained(&dir, &[]);
    let t = task_list().iter().position(|x| x.name == "C1").unwrap() as u8;
    let mut agent = Agent::load(&run, 9).unwrap();
    assert_eq!(agent.beta(), agent.experiment().learner.beta_end);
    let n = 400;
    let mut envs = VecEnv::new(agent.experiment(), n, TaskChoice::Fixed(t), Autoreset::NextStep, 1).unwrap();
    let mut b = Buffers::new(n);
    envs.reset(Some(&(0..n as u64).collect::<Vec<_>>()), None, b.out()).unwrap();
    let (mut greedy, mut soft, mut again) = (vec![0; 2 * n], vec![0; 2 * n], vec![0; 2 * n]);
    let mut m = vec![0; n];
    agent.act(&b.obs, Choice::Greedy, &mut greedy, &mut m).unwrap();
    agent.act(&b.obs, Choice::SoftMax, &mut soft, &mut m).unwrap();
    assert!(soft.iter().all(|a| (0..11).contains(a)) && m.iter().all(|k| (0..3).contains(k)));
    let differ = greedy.iter().zip(&soft).filter(|(g, s)| g != s).count();
    assert!(differ > 0 && differ < n, "soft-max differs from greedy on {differ} of {} actions", 2 * n);
    Agent::load(&run, 9).unwrap().act(&b.obs, Choice::SoftMax, &mut again, &mut m).unwrap();
    assert_eq!(soft, again, "the same seed draws the same actions");
}

/// Observations that are not the environment's rows are refused with a line naming the row.
#[test]
fn act_refuses_rows_it_cannot_read() {
    let dir = scratch("agent", "bad");
    let run = trained(&dir, &[]);
    let mut agent = Agent::load(&run, 0).unwrap();
    let t = task_list().iter().position(|x| x.name == "C1").unwrap();
    let mut row = vec![0.0f32; OBS];
    row[0] = 1.5;
    row[4 + t] = 1.0;
    let (mut a, mut m) = (vec![0; 2], vec![0; 1]);
    agent.act(&row, Choice::Greedy, &mut a, &mut m).unwrap();
    let err = |row: &[f32]| agent_err(&run, row);
    assert!(err(&row[..OBS - 1]).contains("not rows of 22"));
    let mut two = row.clone();
    two[4 + t + 1] = 1.0;
    assert!(err(&two).contains("not a single 1"));
    let mut unseen = vec![0.0f32; OBS];
    unseen[4 + task_list().iter().position(|x| x.name == "T2T1").unwrap()] = 1.0;
    let e = err(&unseen);
    assert!(e.contains("task T2T1") && e.contains("trained on T1, T2, T3, C1, C2, C3"), "{e}");
    let mut bits = row.clone();
    bits[OBS - 1] = 0.5;
    assert!(err(&bits).contains("bits"));
    let missing = dir.join("none");
    assert!(matches!(Agent::load(&missing, 0), Err(AgentError::Output(_))));
}

fn agent_err(run: &std::path::Path, row: &[f32]) -> String {
    let mut agent = Agent::load(run, 0).unwrap();
    let n = row.len().div_ceil(OBS).max(1);
    let (mut a, mut m) = (vec![0; 2 * n], vec![0; n]);
    agent.act(row, Choice::Greedy, &mut a, &mut m).unwrap_err().to_string()
}

/// Property: a batch acts as its rows would one piece at a time — greedy and soft-max, for a
/// batch of 10,000 rows (more than `act` evaluates at once) against pieces of 700 rows under
/// the same seed — and a batch refused for its last row draws nothing (the next soft-max
/// call draws what a fresh agent's first call draws).
#[test]
fn a_large_batch_acts_as_its_pieces() {
    let dir = scratch("agent", "blocks");
    let run = trained(&dir, &[]);
    let t = task_list().iter().position(|x| x.name == "C3").unwrap() as u8;
    let n = 10_000;
    let exp = Agent::load(&run, 0).unwrap().experiment().clone();
    let mut envs = VecEnv::new(&exp, n, TaskChoice::Fixed(t), Autoreset::NextStep, 1).unwrap();
    let mut b = Buffers::new(n);
    envs.reset(Some(&(0..n as u64).collect::<Vec<_>>()), None, b.out()).unwrap();
    for choice in [Choice::Greedy, Choice::SoftMax] {
        let (mut whole, mut whole_m) = (vec![0; 2 * n], vec![0; n]);
        Agent::load(&run, 5).unwrap().act(&b.obs, choice, &mut whole, &mut whole_m).unwrap();
        let mut pieces = Agent::load(&run, 5).unwrap();
        let (mut parts, mut parts_m) = (vec![0; 2 * n], vec![0; n]);
        for (k, rows) in b.obs.chunks(700 * OBS).enumerate() {
            let m = rows.len() / OBS;
            pieces.act(rows, choice, &mut parts[2 * 700 * k..][..2 * m], &mut parts_m[700 * k..][..m]).unwrap();
        }
        assert_eq!((&whole, &whole_m), (&parts, &parts_m), "{choice:?}: the whole batch and its pieces choose alike");
    }
    let mut bad = b.obs.clone();
    bad[(n - 1) * OBS + 4] = 1.0;
    let mut agent = Agent::load(&run, 5).unwrap();
    let (mut a, mut m) = (vec![0; 2 * n], vec![0; n]);
    let e = agent.act(&bad, Choice::SoftMax, &mut a, &mut m).unwrap_err().to_string();
    assert!(e.starts_with(&format!("observation row {}", n - 1)), "{e}");
    let (mut fresh, mut fresh_m) = (vec![0; 2 * n], vec![0; n]);
    agent.act(&b.obs, Choice::SoftMax, &mut a, &mut m).unwrap();
    Agent::load(&run, 5).unwrap().act(&b.obs, Choice::SoftMax, &mut fresh, &mut fresh_m).unwrap();
    assert_eq!((a, m), (fresh, fresh_m), "a refused batch drew nothing");
}
