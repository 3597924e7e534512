//! The crate-level error: every layer's error, so that the command line uses `?` throughout
//! and prints one line (SPEC §6: "bad input gets a one-line error naming the problem").

use crate::arm::world::WorldError;
use crate::engine::eval::BackendError;
use crate::engine::EngineError;
use crate::experiment::ExperimentError;
use crate::report::ReportError;
use crate::rundir::OutputError;
use crate::simulate::CaseError;
use crate::sweep::SweepError;
use crate::train::TrainError;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error(transparent)]
    World(#[from] WorldError),
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    #[error(transparent)]
    Engine(#[from] EngineError),
    #[error(transparent)]
    Backend(#[from] BackendError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error(transparent)]
    Train(#[from] TrainError),
    #[error(transparent)]
    Sweep(#[from] SweepError),
    #[error(transparent)]
    Report(#[from] ReportError),
    /// A command-line value that parsed but cannot be used.
    #[error("{0}")]
    Usage(String),
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    #[error("the state stopped being finite during period {0} (the last line holds the last finite state)")]
    NonFinite(usize),
    /// A sweep stopped on request (a signal), checkpointed, to be resumed.
    #[error("stopped on request; continue with --resume")]
    Stopped,
}

impl Error {
    /// The message on one line.
    pub fn line(&self) -> String {
        self.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
    }
}
