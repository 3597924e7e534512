//! A sweep as every face runs it: [`run`](super::run()) on a worker thread (on a pool of its
//! own where the caller names a thread count), its progress polled on the caller's thread
//! at a fixed interval — one poll that serves the command line's bar and the Python face's
//! callback — and how it ended in words ([`Finish::lines`]).

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Duration;

use super::run::{run, Finish, Progress};
use super::{Plan, SweepError};
use crate::engine::eval::Backend;

/// How often [`watched`] polls: often enough for a live bar, rarely enough to cost nothing.
pub const POLL: Duration = Duration::from_millis(200);

/// Runs (or, with `resume`, continues) `plan` in `out` as [`run`](super::run()) does, on a
/// pool of `threads` threads (`None`: rayon's global pool), and calls `poll` on this thread
/// every [`POLL`] with the latest progress, and once more at the end of a finished sweep
/// (every learner-cycle done). `poll` returning `false` asks for a stop, as `stop` does:
/// every learner stops at the end of its cycle, checkpointed there. A panic of the sweep is
/// resumed here.
pub fn watched(
    plan: &Plan,
    out: &Path,
    resume: bool,
    backend: Backend,
    threads: Option<usize>,
    stop: &AtomicBool,
    mut poll: impl FnMut(&Progress) -> bool,
) -> Result<Finish, SweepError> {
    let pool = threads.map(crate::threads::pool).transpose()?;
    let total = plan.learner_cycles();
    // Before the first cycle ends a resumed sweep's earlier cycles are not counted yet.
    let latest = Mutex::new(Progress { learner_cycles_done: 0, learner_cycles: total, cycles_ended: 0, agent_steps: 0, seconds: 0.0 });
    let now = |latest: &Mutex<Progress>| *latest.lock().expect("a report never panics holding it");
    let caller = std::thread::current();
    let finish = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let go = || run(plan, out, resume, backend, stop, |p| *latest.lock().expect("a poll never panics holding it") = *p);
            let finish = match &pool {
                Some(pool) => pool.install(go),
                None => go(),
            };
            // The caller's wait ends now, not at its next poll.
            caller.unpark();
            finish
        });
        while !worker.is_finished() {
            std::thread::park_timeout(POLL);
            if !poll(&now(&latest)) {
                stop.store(true, Ordering::Relaxed);
            }
        }
        worker.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic))
    })?;
    if let Finish::Done { .. } = finish {
        poll(&Progress { learner_cycles_done: total, ..now(&latest) });
    }
    Ok(finish)
}

impl Finish {
    /// How the sweep ended, in lines a face prints as they are: for a finished sweep the
    /// floor under its wall time (if it ran a step) and where its summary is; for a stopped
    /// one how far it got. (How to go on is the face's to say: `--resume`, `resume=True`.)
    pub fn lines(&self, out: &Path) -> Vec<String> {
        match self {
            Finish::Done { summaries, floor } => {
                let decomposed = summaries.iter().filter(|s| s.all_decomposed() == Some(true)).count();
                let summary = crate::rundir::shown_path(&out.join("summary.csv"));
                let wrote = format!("wrote {summary} ({} learners, {decomposed} decomposed every composite)", summaries.len());
                floor.iter().map(|f| f.line()).chain([wrote]).collect()
            }
            Finish::Stopped { learner_cycles_done, learner_cycles } => vec![format!(
                "stopped: every learner at the end of a cycle ({learner_cycles_done} of {learner_cycles} learner-cycles done), \
                 checkpointed there"
            )],
        }
    }
}
