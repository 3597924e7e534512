//! The crate-level error: every layer's error, so that the command line uses `?` throughout
//! and prints one line (SPEC §6: "bad input gets a one-line error naming the problem").

use crate::arm::world::WorldError;
use crate::engine::eval::BackendError;
use crate::engine::EngineError;
use crate::experiment::ExperimentError;
use crate::replay::ReplayError;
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
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// A command-line value that parsed but cannot be used.
    #[error("{0}")]
    Usage(String),
    /// The process could not set itself up (signal handlers, its own path, its threads).
    #[error("{what}: {source}")]
    Process {
        what: String,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write to standard output: {0}")]
    Stdout(std::io::Error),
    #[error("the state stopped being finite during period {0} (the last line holds the last finite state)")]
    NonFinite(usize),
    /// A sweep stopped on request (a signal), checkpointed, to be resumed.
    #[error("stopped on request; continue with --resume")]
    Stopped,
}

impl Error {
    /// The message on one line, at most [`LINE`] characters: a longer one (an error that
    /// quotes a huge value) keeps its start, which names the problem, and its end.
    pub fn line(&self) -> String {
        cut_line(&self.to_string().split_whitespace().collect::<Vec<_>>().join(" "))
    }
}

/// The longest error line printed whole.
pub const LINE: usize = 1000;

/// `text` if it has at most [`LINE`] characters; otherwise its first 700 and last 200, with
/// how many were cut between them.
fn cut_line(text: &str) -> String {
    let n = text.chars().count();
    if n <= LINE {
        return text.to_string();
    }
    let head: String = text.chars().take(700).collect();
    let tail: String = text.chars().skip(n - 200).collect();
    format!("{head} … [{} characters cut] … {tail}", n - 900)
}

#[cfg(test)]
mod tests {
    use super::{cut_line, LINE};

    #[test]
    fn a_long_line_keeps_its_start_and_end() {
        assert_eq!(cut_line("short"), "short");
        let long = format!("--set learner.sigma: not a number: {}", "9".repeat(10_000_000));
        let cut = cut_line(&long);
        assert!(cut.chars().count() < LINE + 50 && cut.starts_with("--set learner.sigma: not a number: 999"), "{}", &cut[..100]);
        assert!(cut.contains(&format!("[{} characters cut]", long.len() - 900)));
    }
}
