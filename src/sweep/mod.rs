//! `cqlarm sweep`: seeds × variants as learners run in lockstep (SPEC §4.2, §6, §9).
//!
//! - [`plan`]: what a sweep runs — its variants' experiments, seeds, shard — checked before
//!   any work, and described for `--dry-run`;
//! - [`run`](mod@run): the orchestration — the engines' learners trained together without waiting for
//!   each other, run directories, checkpoints and resume, the final evaluation;
//! - [`summary`]: `summary.csv`, one row per learner;
//! - [`floor`]: the bound under the wall time that the sweep states at its end;
//! - [`watch`]: the run as every face runs it — on a worker thread, polled for progress,
//!   its end described.
//!
//! Checkpoints are written at cycle boundaries (atomically), so a killed sweep resumes with
//! `--resume` and ends bit-identical to an uninterrupted one. A stop request (SIGTERM, SIGINT)
//! stops each learner at the end of the cycle it is in, checkpointed there; a
//! directory is locked ([`lock`]) while a process writes to it; [`status`] reads progress. `--shard i/n` runs a fixed
//! subset of the learners, so shards can run on different machines (a Slurm job array) and
//! `report` reads their directories together.

pub mod floor;
pub mod lock;
pub mod plan;
pub mod run;
pub mod slurm;
pub mod status;
pub mod summary;
pub mod watch;

pub use floor::Floor;
pub use plan::{Plan, PlanLearner, Request, Shard};
pub use run::{run, Finish, Progress, SweepManifest};
pub use watch::watched;

/// Why a sweep cannot start or continue.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error(transparent)]
    Output(#[from] crate::rundir::OutputError),
    #[error(transparent)]
    Experiment(#[from] crate::experiment::ExperimentError),
    #[error(transparent)]
    Engine(#[from] crate::engine::EngineError),
    #[error(transparent)]
    Backend(#[from] crate::engine::eval::BackendError),
    /// A request the sweep cannot run (Slurm's, and limits that no one field breaks).
    #[error("{0}")]
    Request(String),
    /// A field of the request out of its range, named as [`Request`] names it: each face
    /// words it in its own terms (`--first-seed`, `first_seed=`).
    #[error("{field} {message}")]
    Field { field: &'static str, message: String },
    #[error(transparent)]
    Threads(#[from] crate::threads::ThreadsError),
    #[error(transparent)]
    Memory(#[from] crate::memory::OutOfMemory),
    #[error("{0} already holds a sweep (manifest.json): resume it, or write to another directory")]
    Exists(String),
    #[error("{0} holds a sweep of a different configuration ({1}); nothing was changed")]
    Different(String, String),
    #[error("{0} holds no sweep to resume (no manifest.json)")]
    Missing(String),
    #[error("{0} is in use by {1}: one sweep process per directory (a killed holder's lock is released by the kernel)")]
    Locked(String, String),
}
