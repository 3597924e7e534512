//! The rayon pools the faces build from a caller's `threads`: one rule for the command line's
//! `--threads` and the Python face's `threads=`.

/// The most threads a pool may have (far beyond any machine's cores: a larger count is a
/// mistake, and starting it would take the machine's memory).
pub const MAX_THREADS: usize = 1024;

/// Why a pool was not built.
#[derive(Debug, thiserror::Error)]
pub enum ThreadsError {
    #[error("threads must be 1 to {MAX_THREADS}, got {0}")]
    Range(usize),
    #[error("cannot start {threads} threads: {message}")]
    Start { threads: usize, message: String },
}

/// `threads` checked against [`MAX_THREADS`].
pub fn check(threads: usize) -> Result<usize, ThreadsError> {
    if (1..=MAX_THREADS).contains(&threads) {
        Ok(threads)
    } else {
        Err(ThreadsError::Range(threads))
    }
}

/// A pool of `threads` threads.
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, ThreadsError> {
    builder(threads)?.build().map_err(|e| ThreadsError::Start { threads, message: e.to_string() })
}

/// Rayon's global pool with `threads` threads (once per process).
pub fn global(threads: usize) -> Result<(), ThreadsError> {
    builder(threads)?.build_global().map_err(|e| ThreadsError::Start { threads, message: e.to_string() })
}

fn builder(threads: usize) -> Result<rayon::ThreadPoolBuilder, ThreadsError> {
    Ok(rayon::ThreadPoolBuilder::new().num_threads(check(threads)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_count_outside_one_to_the_limit_is_refused() {
        assert_eq!(check(0).unwrap_err().to_string(), "threads must be 1 to 1024, got 0");
        assert!(matches!(check(MAX_THREADS + 1), Err(ThreadsError::Range(1025))));
        assert_eq!(check(1).unwrap(), 1);
        assert_eq!(pool(2).unwrap().current_num_threads(), 2);
    }
}
