//! Embeds the git commit the binary was built from (for run manifests), if known, with
//! `-dirty` where tracked files differed from it.
//!
//! It reruns when the commit can have changed (`HEAD`, the folder of the branch it names, the packed
//! refs) or a file that goes into the build (`src`, `kernels`, the manifests), not on every
//! change of `.git/index`: git rewrites the index whenever it refreshes its stat cache (a
//! `git status` does), which made every `cargo bench` after a git command rebuild the library.
use std::process::Command;

/// The trimmed output of `git <args>`, if git ran and succeeded.
fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok().filter(|o| o.status.success())?;
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn main() {
    let mut watched: Vec<String> = ["src", "kernels", "build.rs", "Cargo.toml", "Cargo.lock"].map(String::from).to_vec();
    watched.extend(["HEAD", "packed-refs"].iter().filter_map(|name| git(&["rev-parse", "--git-path", name])));
    // The branch's folder, not its file: a fresh clone keeps the branch in `packed-refs`,
    // and its first commit creates the file.
    let branch = git(&["rev-parse", "--symbolic-full-name", "HEAD"]).filter(|b| b.starts_with("refs/"));
    let branch_file = branch.and_then(|b| git(&["rev-parse", "--git-path", &b]));
    watched.extend(branch_file.and_then(|f| std::path::Path::new(&f).parent().map(|d| d.to_string_lossy().into_owned())));
    // A path that does not exist would make every build rerun this script.
    for path in watched.iter().filter(|p| std::path::Path::new(p).exists()) {
        println!("cargo:rerun-if-changed={path}");
    }
    let commit = git(&["rev-parse", "HEAD"]);
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).map(|s| !s.is_empty());
    let value = match (commit, dirty) {
        (Some(c), Some(true)) => format!("{c}-dirty"),
        (Some(c), _) => c,
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=CQLARM_GIT_COMMIT={value}");
}
