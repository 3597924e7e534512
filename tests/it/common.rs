//! Helpers shared by the integration tests.

use std::path::Path;
use std::process::{Command, Output};

/// The schedule of the tests that train through the CLI: 2 + 2 cycles of 90 trials at the
/// quick scale's rates, greedy evaluation from 30 starts.
pub const TINY: [&str; 10] =
    ["--scale", "quick", "--trials-per-cycle", "90", "--cycles-elemental", "2", "--cycles-composite", "2", "--eval-starts", "30"];

/// Runs the `cqlarm` binary built for these tests.
pub fn cqlarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cqlarm")).args(args).output().expect("cqlarm runs")
}

/// A fresh, empty scratch directory, removed when the test ends (`tempfile`); it reads as
/// the `Path` it holds.
pub struct Scratch(tempfile::TempDir);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.path().as_os_str()
    }
}

/// A scratch directory for test `name` of suite `suite` (the names show in its path).
pub fn scratch(suite: &str, name: &str) -> Scratch {
    Scratch(tempfile::Builder::new().prefix(&format!("cqlarm-{suite}-{name}-")).tempdir().expect("a scratch directory"))
}

/// Checks the failure contract — a non-zero exit and exactly one line on stderr — and
/// returns that line.
pub fn one_line_failure(o: &Output) -> String {
    assert!(!o.status.success(), "accepted: {}", String::from_utf8_lossy(&o.stdout));
    let err = String::from_utf8(o.stderr.clone()).unwrap();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

/// Checks that a command succeeded, showing its stderr otherwise.
pub fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The bytes of a file the test expects to exist (a panic naming it otherwise).
pub fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A quick-scale learner (seed 5, 30 + 6 cycles of 1,000 trials, 40 held-out starts) trained
/// into `dir/run`, with `extra` train options; returns the run directory. It succeeds on part
/// of its starts (greedy T1 0.775, C1 0.55 without noise), so that a comparison of successes
/// can fail.
pub fn trained(dir: &Path, extra: &[&str]) -> std::path::PathBuf {
    let run = dir.join("run");
    let mut args = vec!["train", "--seed", "5", "--scale", "quick", "--trials-per-cycle", "1000"];
    args.extend(["--cycles-elemental", "30", "--cycles-composite", "6", "--eval-starts", "40", "--quiet"]);
    args.extend(["--out", run.to_str().unwrap()]);
    args.extend_from_slice(extra);
    ok(&cqlarm(&args));
    run
}
