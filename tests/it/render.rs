//! `cqlarm render`: a learner's greedy episodes as an animated GIF.

use crate::common::{cqlarm, ok, one_line_failure, scratch, trained};

fn trained_run(dir: &std::path::Path) -> std::path::PathBuf {
    trained(dir, &[])
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Property: the episodes `render` shows are `eval`'s trials — over all 40 held-out starts,
/// the episodes it reports as reaching their destination are as many as the greedy
/// successes `eval` counts, for an elemental and a composite task; the GIF is a GIF of the
/// frames it says, and a composite episode that succeeds names one module per stage.
#[test]
fn the_episodes_rendered_are_evals_trials() {
    let dir = scratch("render", "eval");
    let run = trained_run(&dir);
    let eval = cqlarm(&["eval", run.to_str().unwrap()]);
    ok(&eval);
    let summary: serde_json::Value = serde_json::from_slice(&eval.stdout).unwrap();
    for task in ["T1", "C1"] {
        let gif = dir.join(format!("{task}.gif"));
        let o = cqlarm(&["render", run.to_str().unwrap(), "--task", task, "--episodes", "40", "--out", gif.to_str().unwrap()]);
        ok(&o);
        let text = stdout(&o);
        let reached = text.lines().filter(|l| l.contains(": reached in")).count();
        let rate = summary["greedy_success"][task].as_f64().unwrap();
        assert!(rate > 0.0 && rate < 1.0, "{task}: the learner succeeds on some starts, not all ({rate})");
        assert_eq!(reached, (rate * 40.0).round() as usize, "{task}: render reached {reached} of 40, eval {rate}\n{text}");
        let bytes = std::fs::read(&gif).unwrap();
        assert_eq!(&bytes[..6], b"GIF89a");
        let frames: usize = text.split(" frames of ").next().unwrap().rsplit('(').next().unwrap().parse().unwrap();
        let mut decoder = gif::DecodeOptions::new().read_info(bytes.as_slice()).unwrap();
        let mut n = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            n += 1;
        }
        assert_eq!(n, frames);
        if task == "C1" {
            for line in text.lines().filter(|l| l.contains(": reached in")) {
                assert_eq!(line.matches(" → ").count(), 1, "C1 has two stages, so two modules: {line}");
            }
        }
    }
}

/// Property: `--compare` puts cycle 0 beside the checkpoint (twice the width and a
/// separator), `--untrained` shows the untrained learner alone, `--size` sets the frame, and
/// the default output goes into the run directory.
#[test]
fn compare_untrained_and_size_shape_the_animation() {
    let dir = scratch("render", "shape");
    let run = trained_run(&dir);
    let r = run.to_str().unwrap();
    let o = cqlarm(&["render", r, "--compare", "--episodes", "1"]);
    ok(&o);
    assert!(stdout(&o).contains("of 514×256"), "{}", stdout(&o));
    assert!(stdout(&o).contains("untrained C1, start 0") && stdout(&o).contains("trained C1, start 0"));
    assert!(run.join("render-C1-compare.gif").is_file());
    let o = cqlarm(&["render", r, "--untrained", "--size", "320x200", "--task", "T2"]);
    ok(&o);
    assert!(stdout(&o).contains("of 320×200"), "{}", stdout(&o));
    assert!(!stdout(&o).contains("\ntrained"));
    assert!(run.join("render-T2-untrained.gif").is_file());
}

/// Bad input gets one line and a non-zero exit, and writes nothing.
#[test]
fn bad_render_requests_get_one_line() {
    let dir = scratch("render", "bad");
    let run = trained_run(&dir);
    let r = run.to_str().unwrap();
    let missing = dir.join("nothing");
    for (args, says) in [
        (vec!["render", r, "--task", "C9"], "never saw task C9"),
        (vec!["render", r, "--episodes", "0"], "--episodes must be 1 to"),
        (vec!["render", missing.to_str().unwrap()], "cannot read"),
        (vec!["render", r, "--size", "8"], "each side must be 16 to 4096"),
    ] {
        let o = cqlarm(&args);
        let line = one_line_failure(&o);
        assert!(line.contains(says), "{args:?}: {line}");
    }
    let o = cqlarm(&["render", r, "--size", "3x"]);
    assert!(!o.status.success());
    let o = cqlarm(&["render", r, "--untrained", "--compare"]);
    assert!(!o.status.success());
    let gifs = std::fs::read_dir(&run).unwrap().flatten().filter(|e| e.path().extension().is_some_and(|x| x == "gif")).count();
    assert_eq!(gifs, 0, "a refused request writes nothing");
}
