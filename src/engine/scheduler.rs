//! Training without a barrier: every group of learners runs on a worker thread, and every
//! learner goes from one cycle to the next as soon as its own cycle's trials are over. The
//! learners never wait for each other, so a learner that takes longer than the rest (one
//! whose composite trials run long in phase 2) holds up only itself.
//!
//! A group runs until one of its learners ends a cycle; that learner's boundary is handed to
//! the caller's `on_cycle` (on the worker thread: its metrics, its checkpoint), the learner
//! begins its next cycle unless it pauses there, and the group goes on. Between two of its
//! boundaries a worker keeps its group, unless a waiting group has more cycles left: the
//! group with a slow learner in it (it falls behind in cycles) gets a thread first, so that
//! as little as possible of its work is left when the other groups are done. (What is left
//! is that learner's own last steps and those of its group, which no schedule can share
//! out: on a paper sweep with one straggler, ≈ 30–60 s on one thread with groups of 8,
//! ≈ 3 minutes with groups of 16, one group a thread; `experiments/speed/README.md`.)
//!
//! A learner's results depend only on its own streams (the engine's header), so neither the
//! order in which groups run nor the thread that runs them changes a bit.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use super::lockstep::{group_periods, Engine, Group};
use super::{EngineError, Run};
use crate::arm::lanes::LaneKernel;
use crate::cmac::index::LaneEncoder;
use crate::engine::metrics::CycleMetrics;
use crate::engine::rollout::TrialRules;
use crate::experiment::Experiment;

/// A learner at the end of one of its cycles, as [`run_engines`] hands it to its caller.
pub struct Boundary<'a> {
    /// The engine among those trained, and the learner's index in its `runs`.
    pub engine: usize,
    pub index: usize,
    pub exp: &'a Experiment,
    pub run: &'a Run,
    pub metrics: CycleMetrics,
    /// Whether the learner stops here in this call: it has finished (every cycle done, or
    /// diverged), a stop was asked for, it has run the cycles it was given, or another
    /// learner's boundary or the engine failed. A caller checkpoints such a learner, so that
    /// it can be continued from here.
    pub last: bool,
}

/// The time a learner spent as the only one inside a cycle in its group: the speed of a
/// chunk that serves one learner, which sets a sweep's floor (`sweep::Floor`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Alone {
    pub seconds: f64,
    pub steps: u64,
}

/// Where the workers' time went in one [`run_engines`] call.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timing {
    /// Per engine, per learner (as in its `runs`): its time alone in its group.
    pub alone: Vec<Vec<Alone>>,
    /// The wall seconds the workers spent on groups (periods and `on_cycle`), summed over
    /// them.
    pub busy_seconds: f64,
    /// The CPU seconds the worker threads spent on them (each thread's own clock, so time
    /// another process takes from a core is not counted): the work a perfect schedule would
    /// share out over `threads`.
    pub cpu_seconds: f64,
    pub threads: usize,
}

/// Trains the learners of `engines` without a barrier between their cycles: each learner
/// runs at most `cycles` more cycles (all it has left with `None`), and none begins a cycle
/// after `stop` is set. `on_cycle` sees every learner's every boundary, on the worker thread
/// that reached it. The first error it or the engine returns is returned once every other
/// learner has reached its next boundary (marked `last`): only the learners of a group
/// whose engine failed are left inside a cycle. Returns where the workers' time went.
pub fn run_engines<E, F>(engines: &mut [Engine], cycles: Option<u32>, stop: &AtomicBool, on_cycle: F) -> Result<Timing, E>
where
    E: From<EngineError> + Send,
    F: Fn(Boundary<'_>) -> Result<(), E> + Sync,
{
    let alone = Mutex::new(engines.iter().map(|e| vec![Alone::default(); e.runs.len()]).collect());
    let shared = Shared {
        stop,
        failed: AtomicBool::new(false),
        error: Mutex::new(None),
        on_cycle,
        alone,
        busy_nanos: AtomicU64::new(0),
        cpu_nanos: AtomicU64::new(0),
    };
    let mut units = Vec::new();
    for (e, engine) in engines.iter_mut().enumerate() {
        let Engine { exp, rules, kernel, encoder, runs, group, groups } = engine;
        let (exp, rules, kernel, encoder): (&Experiment, &TrialRules, &LaneKernel, &LaneEncoder) = (exp, rules, kernel, encoder);
        let per = *group;
        for (k, (runs, group)) in runs.chunks_mut(per).zip(groups.iter_mut()).enumerate() {
            let until = runs.iter().map(|r| cycles.map_or(u32::MAX, |c| r.cycles_done.saturating_add(c))).collect();
            let unit = Unit { engine: e, first: k * per, exp, rules, kernel, encoder, runs, group, until };
            for i in 0..unit.runs.len() {
                if !unit.runs[i].in_cycle() && unit.may_begin(i, &shared) {
                    unit.runs[i].begin_cycle(exp);
                }
            }
            if unit.more() {
                units.push(unit);
            }
        }
    }
    let workers = rayon::current_num_threads().min(units.len());
    let pool = Mutex::new(units);
    rayon::scope(|s| {
        for _ in 0..workers {
            s.spawn(|_| work(&pool, &shared));
        }
    });
    match shared.error.into_inner().expect("no worker panicked holding it") {
        Some(e) => Err(e),
        None => Ok(Timing {
            alone: shared.alone.into_inner().expect("no worker panicked holding it"),
            busy_seconds: shared.busy_nanos.into_inner() as f64 * 1e-9,
            cpu_seconds: shared.cpu_nanos.into_inner() as f64 * 1e-9,
            threads: workers,
        }),
    }
}

/// What every worker shares: the stop asked for, the first error and whether there is one,
/// the caller's `on_cycle`, and the time accounts of [`Timing`].
struct Shared<'s, E, F> {
    stop: &'s AtomicBool,
    failed: AtomicBool,
    error: Mutex<Option<E>>,
    on_cycle: F,
    alone: Mutex<Vec<Vec<Alone>>>,
    busy_nanos: AtomicU64,
    cpu_nanos: AtomicU64,
}

impl<E, F> Shared<'_, E, F> {
    /// Keeps the first error; from now on no learner begins a cycle.
    fn fail(&self, e: E) {
        self.failed.store(true, Ordering::SeqCst);
        self.error.lock().expect("no worker panics holding it").get_or_insert(e);
    }

    fn stopping(&self) -> bool {
        self.stop.load(Ordering::SeqCst) || self.failed.load(Ordering::SeqCst)
    }
}

/// One worker: takes the waiting group with the most cycles left, runs it from boundary to
/// boundary, and trades it for a waiting group only when that one has more cycles left;
/// returns when no group is waiting and its own is done. A group whose engine fails is
/// dropped, its learners inside their cycle.
fn work<E, F>(pool: &Mutex<Vec<Unit<'_>>>, shared: &Shared<'_, E, F>)
where
    E: From<EngineError>,
    F: Fn(Boundary<'_>) -> Result<(), E>,
{
    let mut current: Option<Unit<'_>> = None;
    loop {
        {
            let mut waiting = pool.lock().expect("no worker panics holding it");
            let best = (0..waiting.len()).max_by_key(|&i| (waiting[i].left(), std::cmp::Reverse((waiting[i].engine, waiting[i].first))));
            current = match (current.take().filter(Unit::more), best) {
                (Some(mine), Some(b)) if waiting[b].left() > mine.left() => {
                    let theirs = waiting.swap_remove(b);
                    waiting.push(mine);
                    Some(theirs)
                }
                (Some(mine), _) => Some(mine),
                (None, Some(b)) => Some(waiting.swap_remove(b)),
                (None, None) => return,
            };
        }
        let (busy, cpu) = (Instant::now(), cpu_time::ThreadTime::now());
        let result = current.as_mut().expect("chosen above").run_to_boundary(shared);
        shared.cpu_nanos.fetch_add(cpu.elapsed().as_nanos() as u64, Ordering::Relaxed);
        shared.busy_nanos.fetch_add(busy.elapsed().as_nanos() as u64, Ordering::Relaxed);
        if let Err(e) = result {
            shared.fail(e.into());
            current = None;
        }
    }
}

/// A group of one engine's learners, with what it needs to run them.
struct Unit<'a> {
    engine: usize,
    /// The index of its first learner in the engine's `runs`.
    first: usize,
    exp: &'a Experiment,
    rules: &'a TrialRules,
    kernel: &'a LaneKernel,
    encoder: &'a LaneEncoder,
    runs: &'a mut [Run],
    group: &'a mut Group,
    /// Per learner: the cycle count it stops at in this call.
    until: Vec<u32>,
}

impl Unit<'_> {
    /// Whether learner `i` (at a boundary) may begin another cycle.
    fn may_begin<E, F>(&self, i: usize, shared: &Shared<'_, E, F>) -> bool {
        let run = &self.runs[i];
        !run.finished(self.exp) && run.cycles_done < self.until[i] && !shared.stopping()
    }

    /// Whether any of its learners is inside a cycle.
    fn more(&self) -> bool {
        self.runs.iter().any(Run::in_cycle)
    }

    /// The most cycles of the schedule any of its learners has left (the current one
    /// included): the priority of the group among those waiting.
    fn left(&self) -> u32 {
        let total = self.exp.schedule.cycles();
        self.runs.iter().filter(|r| r.in_cycle()).map(|r| total - r.cycles_done).max().unwrap_or(0)
    }

    /// Runs periods until a learner's cycle is over (or no lane has a trial), then ends every
    /// cycle that is over: hands its boundary to `on_cycle` (whose error is kept in `shared`)
    /// and begins the learner's next. Returns the engine's error, if it fails.
    fn run_to_boundary<E, F>(&mut self, shared: &Shared<'_, E, F>) -> Result<(), EngineError>
    where
        F: Fn(Boundary<'_>) -> Result<(), E>,
    {
        let exp = self.exp;
        // A learner alone in its group (the others finished or paused) is timed: its
        // periods are those of a chunk that serves one learner.
        let mut inside = (0..self.runs.len()).filter(|&i| self.runs[i].in_cycle());
        let lone = match (inside.next(), inside.next()) {
            (Some(i), None) => Some((i, self.runs[i].agent_steps, Instant::now())),
            _ => None,
        };
        let (batch, lanes, mut policy) = self.group.training(exp, &self.rules.tasks, self.encoder, self.runs, self.kernel.solo());
        group_periods(self.kernel.choice().isa, self.rules, self.kernel, batch, lanes, &mut policy, usize::MAX)?;
        if let Some((i, steps, start)) = lone {
            let mut alone = shared.alone.lock().expect("no worker panics holding it");
            let account = &mut alone[self.engine][self.first + i];
            account.seconds += start.elapsed().as_secs_f64();
            account.steps += self.runs[i].agent_steps - steps;
        }
        for i in 0..self.runs.len() {
            if !self.runs[i].cycle_ended(self.group.active[i]) {
                continue;
            }
            let metrics = self.runs[i].end_cycle(exp);
            let last = !self.may_begin(i, shared);
            if let Err(e) =
                (shared.on_cycle)(Boundary { engine: self.engine, index: self.first + i, exp, run: &self.runs[i], metrics, last })
            {
                shared.fail(e);
            } else if !last {
                self.runs[i].begin_cycle(exp);
            }
        }
        Ok(())
    }
}
