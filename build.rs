//! Embeds the git commit the binary was built from (for run manifests), if known.
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/index");
    let commit = Command::new("git")
        .args(["rev-parse", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    let dirty =
        Command::new("git").args(["status", "--porcelain", "--untracked-files=no"]).output().ok().filter(|o| o.status.success()).map(|o| !o.stdout.is_empty());
    let value = match (commit, dirty) {
        (Some(c), Some(true)) => format!("{c}-dirty"),
        (Some(c), _) => c,
        _ => "unknown".to_string(),
    };
    println!("cargo:rustc-env=CQLARM_GIT_COMMIT={value}");
}
