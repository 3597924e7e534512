//! The `cqlarm` command line: parses arguments, calls the library, prints errors.

use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cqlarm::arm::{ArmParams, World};
use cqlarm::experiment::{Ablation, Experiment, Scale};
use cqlarm::simulate::{self, Precision};

#[derive(Parser)]
#[command(name = "cqlarm", version, about = "Compositional Q-Learning on a batched two-link manipulator")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Physics only: run a JSON case and print one JSON line per control period.
    ///
    /// The case: {"arm": {...optional parameters...}, "initial": [θ1, θ̇1, θ2, θ̇2],
    /// "commands": [[Δθ1, Δθ2], ...], "world": false | true | "world.toml"}. Line k holds
    /// the state after period k (line 0 the initial state) and the event that ended the
    /// run, if any: {"kind": "collision", "link": 1|2}, {"kind": "arrival", "destination":
    /// 1|2|3} or {"kind": "non_finite"}.
    Simulate {
        /// The case file (JSON); `-` reads standard input.
        #[arg(long)]
        case: PathBuf,
        /// f64: the scalar reference; f32: the batched lane kernel (batch of one).
        #[arg(long, value_enum, default_value = "f64")]
        precision: Precision,
    },
    /// Train one CQ-L learner (SPEC §4) and write its run directory.
    ///
    /// Phase 1 presents the elemental tasks, phase 2 all tasks; the run directory gets
    /// manifest.json, metrics.csv (one row per cycle), checkpoint.bin and summary.json
    /// (greedy success on held-out starts, the modules chosen, the decomposition).
    Train {
        /// The learner's seed: every random draw comes from streams derived from it.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// baseline, six-modules, twelve-composites or noise (the paper's §7).
        #[arg(long, value_enum, default_value = "baseline")]
        ablation: Ablation,
        /// The run directory (created; one that already holds a run is refused).
        /// Default: runs/train/<ablation>-seed<S>.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        config: ExperimentArgs,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Train seeds × ablations in lockstep, one run directory per learner, and summarise.
    ///
    /// Writes DIR/manifest.json (the plan), DIR/<ablation>/seed-<s>/ (as `train`), and
    /// DIR/summary.csv (one row per learner). Checkpoints at cycle boundaries let
    /// `--resume` continue a killed sweep to the same result.
    Sweep {
        /// Number of seeds: learners get seeds first-seed .. first-seed + N − 1.
        #[arg(long)]
        seeds: u64,
        /// The first seed.
        #[arg(long, default_value_t = 0)]
        first_seed: u64,
        /// Ablations to run (repeatable): baseline, six-modules, twelve-composites, noise, or
        /// all. Default: baseline.
        #[arg(long = "ablation", value_enum)]
        ablations: Vec<AblationArg>,
        /// The sweep directory. Default: runs/sweep.
        #[arg(long, default_value = "runs/sweep")]
        out: PathBuf,
        /// Worker threads (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Continue the sweep in --out from its checkpoints (the configuration must match).
        #[arg(long)]
        resume: bool,
        /// Run only shard i of n (0-based: learner k belongs to shard k mod n), e.g. for a
        /// Slurm job array: --shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT.
        #[arg(long)]
        shard: Option<cqlarm::sweep::Shard>,
        /// Print the plan (learners, memory, estimated agent steps and time) and stop.
        #[arg(long)]
        dry_run: bool,
        /// Write each learner's checkpoint every this many cycles (and at its end).
        #[arg(long, default_value_t = cqlarm::train::CHECKPOINT_EVERY)]
        checkpoint_every: u32,
        /// Where the Q-values of the final greedy evaluation are computed (the same numbers
        /// either way; gpu needs a build with --features gpu).
        #[arg(long, value_enum, default_value = "cpu")]
        backend: cqlarm::engine::eval::Backend,
        #[command(flatten)]
        config: ExperimentArgs,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Greedy success of a saved learner (its run directory's checkpoint) on held-out starts.
    Eval {
        /// A run directory written by `train`.
        run_dir: PathBuf,
        /// Held-out start states per task (default: the run's own).
        #[arg(long)]
        starts: Option<usize>,
        /// Where the Q-values of greedy evaluation are computed (the same numbers either way).
        #[arg(long, value_enum, default_value = "cpu")]
        backend: cqlarm::engine::eval::Backend,
    },
    /// Write report.md with the paper's Figures 2, 4, 5 and 6 from run directories.
    ///
    /// DIR is a run directory or a folder holding several (up to 3 levels down); seeds of
    /// the same ablation are drawn as their mean with a min–max band.
    Report {
        /// A run directory, or a folder of them.
        dir: PathBuf,
        /// Where report.md and the figures go (default: DIR/report).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Check the world (inverse-kinematic solutions, blocked paths) and draw it (Figure 2).
    World {
        /// A world file (TOML, see examples/world.toml); the built-in default without it.
        #[arg(long)]
        world: Option<PathBuf>,
        /// Write the picture as PNG here.
        #[arg(long)]
        png: Option<PathBuf>,
        /// Write the picture as SVG here.
        #[arg(long)]
        svg: Option<PathBuf>,
    },
}

/// The experiment a `train` or `sweep` runs: a scale and overrides.
#[derive(clap::Args, Clone)]
struct ExperimentArgs {
    /// paper: 5,000 trials × (200 + 100) cycles; quick: 1,000 × (60 + 20).
    #[arg(long, value_enum, default_value = "paper")]
    scale: Scale,
    /// Trials per cycle (overrides the scale's).
    #[arg(long)]
    trials_per_cycle: Option<u32>,
    /// Cycles of phase 1, elemental tasks only (overrides the scale's).
    #[arg(long)]
    cycles_elemental: Option<u32>,
    /// Cycles of phase 2, all tasks (overrides the scale's).
    #[arg(long)]
    cycles_composite: Option<u32>,
    /// Arms per learner (1, the default, is the paper's sequential algorithm).
    #[arg(long)]
    arms: Option<usize>,
    /// Held-out start states per task for the greedy success rate.
    #[arg(long)]
    eval_starts: Option<usize>,
    /// A world file (TOML); the built-in default world without it.
    #[arg(long)]
    world: Option<PathBuf>,
    /// Set any parameter by its path in manifest.json's "experiment", e.g.
    /// `--set learner.q_rate=0.5` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

impl ExperimentArgs {
    fn experiment(&self, ablation: Ablation) -> Result<Experiment, String> {
        let mut exp = Experiment::new(ablation, self.scale);
        let s = &mut exp.schedule;
        s.trials_per_cycle = self.trials_per_cycle.unwrap_or(s.trials_per_cycle);
        s.cycles_elemental = self.cycles_elemental.unwrap_or(s.cycles_elemental);
        s.cycles_composite = self.cycles_composite.unwrap_or(s.cycles_composite);
        s.arms = self.arms.unwrap_or(s.arms);
        exp.eval_starts = self.eval_starts.unwrap_or(exp.eval_starts);
        if let Some(path) = &self.world {
            exp.world = World::load(path).map_err(|e| e.to_string())?;
        }
        for kv in &self.sets {
            let (key, value) = kv.split_once('=').ok_or_else(|| format!("--set {kv}: expected KEY=VALUE"))?;
            exp.set(key, value)?;
        }
        exp.validate().map_err(|e| e.to_string())?;
        Ok(exp)
    }
}

/// `--ablation` of a sweep: one of the ablations, or all of them.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum AblationArg {
    Baseline,
    SixModules,
    TwelveComposites,
    Noise,
    All,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // clap's message on one line: the error and the valid values, without the hint.
            let text = e.render().to_string();
            let line: Vec<&str> = text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with("For more information")).collect();
            eprintln!("{}", line.join(" "));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(code) => code,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode, String> {
    match cli.command {
        Command::Simulate { case, precision } => simulate_cmd(case, precision),
        Command::World { world, png, svg } => world_cmd(world, png, svg),
        Command::Train { seed, ablation, out, config, quiet } => {
            let exp = config.experiment(ablation)?;
            let out = out.unwrap_or_else(|| PathBuf::from(format!("runs/train/{}-seed{seed}", ablation.name())));
            train_cmd(&exp, seed, &out, quiet)
        }
        Command::Sweep { seeds, first_seed, ablations, out, threads, resume, shard, dry_run, checkpoint_every, backend, config, quiet } => {
            if seeds == 0 {
                return Err("--seeds must be at least 1".into());
            }
            let mut chosen: Vec<Ablation> = Vec::new();
            for a in if ablations.is_empty() { vec![AblationArg::Baseline] } else { ablations } {
                let add: Vec<Ablation> = match a {
                    AblationArg::Baseline => vec![Ablation::Baseline],
                    AblationArg::SixModules => vec![Ablation::SixModules],
                    AblationArg::TwelveComposites => vec![Ablation::TwelveComposites],
                    AblationArg::Noise => vec![Ablation::Noise],
                    AblationArg::All => Ablation::ALL.to_vec(),
                };
                for a in add {
                    if !chosen.contains(&a) {
                        chosen.push(a);
                    }
                }
            }
            let experiments = chosen.iter().map(|&a| config.experiment(a)).collect::<Result<Vec<_>, _>>()?;
            let seed_list: Vec<u64> = (first_seed..first_seed + seeds).collect();
            let plan = cqlarm::sweep::Plan::new(experiments, seed_list, shard, checkpoint_every);
            if let Some(t) = threads {
                if t == 0 {
                    return Err("--threads must be at least 1".into());
                }
                rayon::ThreadPoolBuilder::new().num_threads(t).build_global().map_err(|e| format!("--threads {t}: {e}"))?;
            }
            if dry_run {
                return emit(&dry_run_text(&plan, &out));
            }
            backend.check()?;
            sweep_cmd(&plan, &out, resume, backend, quiet)
        }
        Command::Report { dir, out } => {
            let out = out.unwrap_or_else(|| dir.join("report"));
            let written = cqlarm::report::report(&dir, &out).map_err(|e| e.to_string())?;
            emit(&written.iter().map(|p| format!("wrote {}", p.display())).collect::<Vec<_>>().join("\n"))
        }
        Command::Eval { run_dir, starts, backend } => {
            let summary = cqlarm::train::evaluate_dir(&run_dir, starts, backend)?;
            emit(&serde_json::to_string_pretty(&summary).expect("serialisable"))
        }
    }
}

/// Prints `text` and a newline to standard output; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> Result<ExitCode, String> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(format!("cannot write to standard output: {e}")),
        _ => Ok(ExitCode::SUCCESS),
    }
}

fn progress_bar(len: u64, quiet: bool, unit: &str) -> indicatif::ProgressBar {
    let bar = if quiet { indicatif::ProgressBar::hidden() } else { indicatif::ProgressBar::new(len) };
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!("{{elapsed_precise}} [{{bar:30}}] {unit} {{pos}}/{{len}} {{msg}} (ETA {{eta}})"))
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar
}

fn sweep_cmd(plan: &cqlarm::sweep::Plan, out: &std::path::Path, resume: bool, backend: cqlarm::engine::eval::Backend, quiet: bool) -> Result<ExitCode, String> {
    let bar = progress_bar(plan.learner_cycles(), quiet, "learner-cycles");
    let summaries = cqlarm::sweep::run(plan, out, resume, backend, |p| {
        bar.set_position(p.learner_cycles_done);
        bar.set_message(format!("{:.0}k agent steps/s", p.agent_steps as f64 / p.seconds.max(1e-9) / 1e3));
    })
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    let decomposed = summaries.iter().filter(|s| s.decomposed.values().all(|v| v.as_bool() == Some(true))).count();
    eprintln!("wrote {} ({} learners, {decomposed} decomposed every composite)", out.join("summary.csv").display(), summaries.len());
    emit(&std::fs::read_to_string(out.join("summary.csv")).map_err(|e| e.to_string())?.trim_end().to_string())
}

fn dry_run_text(plan: &cqlarm::sweep::Plan, out: &std::path::Path) -> String {
    use cqlarm::sweep::Plan;
    let mut lines = Vec::new();
    let exp0 = &plan.experiments[0];
    let s = &exp0.schedule;
    lines.push(format!(
        "sweep plan: {} learner(s) of {} seed(s) × {} ablation(s) [{}]{}",
        plan.learners.len(),
        plan.seeds.len(),
        plan.experiments.len(),
        plan.experiments.iter().map(|e| e.ablation.name()).collect::<Vec<_>>().join(", "),
        plan.shard.map(|sh| format!(", shard {}/{}", sh.index, sh.count)).unwrap_or_default()
    ));
    lines.push(format!(
        "schedule: {} trials × ({} elemental + {} composite) cycles, {} arm(s) per learner",
        s.trials_per_cycle, s.cycles_elemental, s.cycles_composite, s.arms
    ));
    let bytes: usize = plan.learners.iter().map(|l| Plan::learner_bytes(plan.experiments.iter().find(|e| e.ablation == l.ablation).unwrap())).sum();
    lines.push(format!("memory: {:.1} MB of learner tables ({:.1} MB per 3-module learner)", bytes as f64 / 1e6, Plan::learner_bytes(exp0) as f64 / 1e6 * 3.0 / exp0.learner.modules as f64));
    let steps = plan.estimated_agent_steps();
    let rate = probe_rate(plan);
    lines.push(format!(
        "estimated agent steps: {:.2e}; at {:.0}k agent steps/s (measured now on {} thread(s)) ≈ {:.1} min",
        steps,
        rate / 1e3,
        rayon::current_num_threads(),
        steps / rate / 60.0
    ));
    lines.push(format!("output: {}/<ablation>/seed-<s>/ (manifest.json, metrics.csv, checkpoint.bin, summary.json), {}/summary.csv", out.display(), out.display()));
    lines.join("\n")
}

/// Agent steps per second of this plan's engine on this machine now: a short probe.
fn probe_rate(plan: &cqlarm::sweep::Plan) -> f64 {
    let mut exp = plan.experiments[0].clone();
    exp.schedule.trials_per_cycle = 300;
    exp.schedule.cycles_elemental = 1;
    exp.schedule.cycles_composite = 0;
    let learners = plan.learners.len().clamp(1, 8 * rayon::current_num_threads()) as u64;
    let seeds: Vec<u64> = (0..learners).collect();
    let mut engine = cqlarm::engine::Engine::new(exp, &seeds);
    let start = std::time::Instant::now();
    engine.run_cycle();
    let steps: u64 = engine.runs.iter().map(|r| r.agent_steps).sum();
    steps as f64 / start.elapsed().as_secs_f64()
}

fn train_cmd(exp: &Experiment, seed: u64, out: &std::path::Path, quiet: bool) -> Result<ExitCode, String> {
    let bar = progress_bar(exp.schedule.cycles() as u64, quiet, "cycle");
    let summary = cqlarm::train::train(exp, seed, out, |p| {
        let m = p.metrics;
        bar.set_position(m.cycle as u64);
        bar.set_message(format!(
            "phase {}, success {:.2}, {:.0}k agent steps/s",
            m.phase,
            m.successes as f64 / m.trials.max(1) as f64,
            p.agent_steps as f64 / p.seconds.max(1e-9) / 1e3
        ));
    })
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    eprintln!("wrote {}", out.display());
    emit(&serde_json::to_string_pretty(&summary).expect("serialisable"))
}

fn simulate_cmd(case: PathBuf, precision: Precision) -> Result<ExitCode, String> {
    let loaded = simulate::load(&case).map_err(|e| e.to_string())?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut write_error = None;
    let mut last = None;
    simulate::run(&loaded, precision, |line| {
        if write_error.is_none() {
            let text = serde_json::to_string(line).expect("a line always serialises");
            if let Err(e) = writeln!(out, "{text}") {
                write_error = Some(e);
            }
        }
        last = Some(line.clone());
    });
    if let Some(e) = write_error.or_else(|| out.flush().err()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            return Ok(ExitCode::SUCCESS);
        }
        return Err(format!("cannot write to standard output: {e}"));
    }
    match last {
        Some(line) if line.event == Some(simulate::EventLine::NonFinite) => Err(format!(
            "the state stopped being finite during period {} (the last line holds the last finite state)",
            line.period
        )),
        _ => Ok(ExitCode::SUCCESS),
    }
}

fn world_cmd(path: Option<PathBuf>, png: Option<PathBuf>, svg: Option<PathBuf>) -> Result<ExitCode, String> {
    let world = match &path {
        Some(p) => World::load(p).map_err(|e| e.to_string())?,
        None => World::default(),
    };
    let arm = ArmParams::default();
    let mut report = vec![match &path {
        Some(p) => format!("world: {}", p.display()),
        None => "world: built-in default (examples/world.toml)".to_string(),
    }];
    for (k, d) in world.destinations.iter().enumerate() {
        let solutions = world.free_ik_solutions(&arm, *d);
        let shown: Vec<String> = solutions.iter().map(|[a, b]| format!("({a:.3}, {b:.3})")).collect();
        report.push(format!(
            "D{} ({}, {}): {} collision-free inverse-kinematic solution(s) (θ1, θ2) {}",
            k + 1,
            d[0],
            d[1],
            solutions.len(),
            shown.join(" ")
        ));
    }
    let starts = 500;
    let blocked = world.blocked_path_fraction(&arm, starts, 1);
    report.push(format!("straight joint-space paths from {starts} random starts blocked by obstacles: {:.1}%", 100.0 * blocked));
    for target in png.iter().chain(svg.iter()) {
        cqlarm::report::world::draw_world(&arm, &world, target).map_err(|e| e.to_string())?;
        report.push(format!("wrote {}", target.display()));
    }
    emit(&report.join("\n"))
}
