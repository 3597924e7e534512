//! The `cqlarm` command line: parses arguments, calls the library, prints results and errors.

use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cqlarm::arm::{ArmParams, World};
use cqlarm::engine::eval::Backend;
use cqlarm::experiment::{presets, Experiment, Overrides, Scale};
use cqlarm::simulate::{self, Precision};
use cqlarm::Error;

#[derive(Parser)]
#[command(name = "cqlarm", version, about = "Compositional Q-Learning on a batched two-link manipulator")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The built-in presets' names, for `--preset`.
fn preset_parser() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(presets::names())
}

/// The presets and `all`, for a sweep's `--preset`.
fn preset_or_all_parser() -> clap::builder::PossibleValuesParser {
    clap::builder::PossibleValuesParser::new(presets::names().into_iter().chain(["all"]))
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
    Train(TrainArgs),
    /// Train seeds × variants in lockstep, one run directory per learner, and summarise.
    ///
    /// The variants are presets (--preset, repeatable) or the variants of a plan file
    /// (--plan). Writes DIR/manifest.json (the plan), DIR/<variant>/seed-<s>/ (as `train`),
    /// and DIR/summary.csv (one row per learner). Checkpoints at cycle boundaries let
    /// `--resume` continue a killed sweep to the same result.
    Sweep(SweepArgs),
    /// The progress of a sweep or a folder of its shards, read while it runs.
    ///
    /// Per directory: finished, running (the lock's holder, the newest checkpoint's age) or
    /// stopped; learners and learner-cycles done of the total; shards that are missing.
    Status {
        /// A sweep directory, or a folder of shard directories.
        dir: PathBuf,
    },
    /// Greedy success of a saved learner (its run directory's checkpoint) on held-out starts.
    Eval {
        /// A run directory written by `train` or `sweep`.
        run_dir: PathBuf,
        /// Held-out start states per task (default: the run's own).
        #[arg(long)]
        starts: Option<usize>,
        /// Where the Q-values of greedy evaluation are computed (the same numbers either way).
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
    },
    /// Write report.md: statistics across seeds, the claims table, Figures 2 and 4–8.
    ///
    /// Each DIR is a run directory or a folder holding several (up to 3 levels down: a
    /// sweep, its shards, train runs). Seeds of the same variant are summarised with
    /// bootstrap and Wilson intervals and tested against the baseline; the arrays behind
    /// every figure and table go to data/ (.npy and CSV).
    Report {
        /// Run directories, or folders of them.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Where report.md, the figures and data/ go (default: the first DIR/report).
        #[arg(long)]
        out: Option<PathBuf>,
        /// The seed whose checkpoint Figures 7 and 8 show (default: each variant's first
        /// finished seed that has one).
        #[arg(long)]
        seed: Option<u64>,
        /// Where Figure 7's Q-values are computed (the same numbers either way).
        #[arg(long, value_enum, default_value = "cpu")]
        backend: Backend,
        /// Judge the claims again from the per-seed table of the report DIR (its data/),
        /// with no run directory: rewrites DIR/claims.md and DIR/data/claims.csv, and
        /// prints the short claims table.
        #[arg(long, conflicts_with_all = ["out", "seed"])]
        judge: bool,
    },
    /// An animated GIF of a learner's greedy episodes: one frame per control period, the
    /// links and the trail in the colour of the Q-module its gating chose.
    ///
    /// The episodes are `eval`'s trials from the same held-out starts (episode i of
    /// `--start 0` is `eval`'s trial i). `--untrained` shows the same seed's learner at cycle
    /// 0; `--compare` puts cycle 0 and the checkpoint side by side.
    Render(RenderArgs),
    /// Check the world (inverse kinematics, closed-loop stability, free starts, blocked
    /// paths) and draw it (Figure 2).
    World {
        /// A world file (TOML, see cases/world.toml); the built-in default without it.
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

// `cqlarm train`'s arguments (the subcommand's help is its variant's).
#[derive(clap::Args)]
struct TrainArgs {
    /// The learner's seed: every random draw comes from streams derived from it.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The preset to train: the paper's §7 ablations and its comparisons (`--ablation`
    /// is another name for it).
    #[arg(long, alias = "ablation", default_value = "baseline", value_parser = preset_parser())]
    preset: String,
    /// The run directory (created; one that already holds a run is refused).
    /// Default: runs/train/<preset>-seed<S>.
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    config: ExperimentArgs,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

// `cqlarm sweep`'s arguments (the subcommand's help is its variant's).
#[derive(clap::Args)]
struct SweepArgs {
    /// Number of seeds: learners get seeds first-seed .. first-seed + N − 1.
    #[arg(long, required_unless_present = "from_plan")]
    seeds: Option<u64>,
    /// The first seed.
    #[arg(long, default_value_t = 0)]
    first_seed: u64,
    /// Presets to run (repeatable), or `all`: the paper's ablations and its comparisons
    /// (`--ablation` is another name for it). Default: baseline (without --plan).
    #[arg(long = "preset", alias = "ablation", value_parser = preset_or_all_parser())]
    presets: Vec<String>,
    /// A plan file (TOML) listing the variants: [[variant]] name, preset, set = {...}.
    #[arg(long)]
    plan: Option<PathBuf>,
    /// Run the whole plan that `sweep --slurm` wrote (DIR/job-plan.json: its experiments,
    /// seeds and checkpoint interval exactly), or a shard of it with --shard: what the job
    /// array's tasks run.
    #[arg(
        long,
        value_name = "FILE",
        conflicts_with_all = [
            "seeds", "first_seed", "presets", "plan", "checkpoint_every", "scale", "trials_per_cycle", "cycles_elemental",
            "cycles_composite", "arms", "eval_starts", "world", "sets", "slurm"
        ]
    )]
    from_plan: Option<PathBuf>,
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
    /// Print the plan (learners, each variant's difference from the baseline, memory,
    /// estimated agent steps and time) and stop.
    #[arg(long)]
    dry_run: bool,
    /// Write each learner's checkpoint every this many cycles (and at its end).
    #[arg(long, default_value_t = cqlarm::rundir::CHECKPOINT_EVERY)]
    checkpoint_every: u32,
    /// Where the Q-values of the final greedy evaluation are computed (the same numbers
    /// either way; gpu needs a build with --features gpu).
    #[arg(long, value_enum, default_value = "cpu")]
    backend: Backend,
    #[command(flatten)]
    config: ExperimentArgs,
    #[command(flatten)]
    slurm: SlurmArgs,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

// `cqlarm render`'s arguments (the subcommand's help is its variant's).
#[derive(clap::Args)]
struct RenderArgs {
    /// A run directory written by `train` or `sweep`.
    run_dir: PathBuf,
    /// The task (T1–T3, C1, …): default the run's first composite task.
    #[arg(long)]
    task: Option<String>,
    /// Episodes, one after another.
    #[arg(long, default_value_t = 2)]
    episodes: usize,
    /// The first held-out start (the index of `eval`'s trial).
    #[arg(long, default_value_t = 0)]
    start: usize,
    /// The learner at cycle 0 (before training) instead of the checkpoint.
    #[arg(long, conflicts_with = "compare")]
    untrained: bool,
    /// Cycle 0 and the checkpoint side by side.
    #[arg(long)]
    compare: bool,
    /// The frame's size: N (square) or WxH, pixels.
    #[arg(long, default_value = "256", value_parser = frame_size)]
    size: [u32; 2],
    /// Where the GIF goes. Default: RUN_DIR/render-<task>.gif (-untrained, -compare).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `sweep --slurm`: write (and submit) the sweep as a Slurm job array instead of running it.
#[derive(clap::Args, Clone)]
struct SlurmArgs {
    /// Write DIR/sweep.sbatch, a job array whose task k runs shard k of this sweep into
    /// DIR/shard-k (resuming it after a requeue), instead of running the sweep here.
    #[arg(long)]
    slurm: bool,
    /// Tasks of the array (shards of the sweep). Default: one per learner, at most 16.
    #[arg(long, requires = "slurm")]
    array_size: Option<usize>,
    /// The Slurm partition.
    #[arg(long, requires = "slurm")]
    partition: Option<String>,
    /// The wall-time limit of each task (sbatch's --time, e.g. 02:00:00).
    #[arg(long, requires = "slurm")]
    time: Option<String>,
    /// CPUs per task (its sweep's threads).
    #[arg(long, requires = "slurm", default_value_t = 2)]
    cpus_per_task: usize,
    /// Submit the script with sbatch and print the job id.
    #[arg(long, requires = "slurm")]
    submit: bool,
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
    /// `--set learner.alpha_q=0.02` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

impl ExperimentArgs {
    fn overrides(&self) -> Overrides {
        Overrides {
            trials_per_cycle: self.trials_per_cycle,
            cycles_elemental: self.cycles_elemental,
            cycles_composite: self.cycles_composite,
            arms: self.arms,
            eval_starts: self.eval_starts,
            world: self.world.clone(),
            sets: self.sets.clone(),
        }
    }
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
        Ok(()) => ExitCode::SUCCESS,
        Err(Error::Stopped) => ExitCode::from(143),
        Err(e) => {
            eprintln!("error: {}", in_cli_terms(e).line());
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), Error> {
    // A CQLARM_SIMD this CPU cannot run is refused before any work (the library ignores it).
    if let Some(Err(e)) = cqlarm::simd::Choice::from_env() {
        return Err(Error::Usage(e));
    }
    match cli.command {
        Command::Simulate { case, precision } => simulate_cmd(&case, precision),
        Command::World { world, png, svg } => world_cmd(world, png, svg),
        Command::Train(args) => args.run(),
        Command::Sweep(args) => args.run(),
        Command::Report { dirs, judge: true, .. } => {
            let mut lines = Vec::new();
            for dir in &dirs {
                let judged = cqlarm::report::judge(dir)?;
                lines.push(cqlarm::report::markdown::claims_short(&judged.claims).trim_end().to_string());
                lines.extend(judged.benchmark.map(|t| t.trim_end().to_string()));
                lines.extend(judged.written.iter().map(|p| format!("wrote {}", p.display())));
            }
            emit(&lines.join("\n"))
        }
        Command::Report { dirs, out, seed, backend, .. } => {
            let out = out.unwrap_or_else(|| dirs[0].join("report"));
            let options = cqlarm::report::Options { seed, backend, ..Default::default() };
            let judged = cqlarm::report::report(&dirs, &out, &options)?;
            let table = judged.benchmark.map(|t| t.trim_end().to_string());
            let lines = table.into_iter().chain(judged.written.iter().map(|p| format!("wrote {}", p.display())));
            emit(&lines.collect::<Vec<_>>().join("\n"))
        }
        Command::Status { dir } => emit(&cqlarm::sweep::status::lines(&dir)?.join("\n")),
        Command::Render(args) => args.run(),
        Command::Eval { run_dir, starts, backend } => {
            let summary = cqlarm::train::evaluate_dir(&run_dir, starts, backend)?;
            emit(&serde_json::to_string_pretty(&summary).expect("serialisable"))
        }
    }
}

impl TrainArgs {
    fn run(self) -> Result<(), Error> {
        let mut exp = Experiment::preset(&self.preset, self.config.scale)?;
        self.config.overrides().apply(&mut exp)?;
        let out = self.out.unwrap_or_else(|| PathBuf::from(format!("runs/train/{}-seed{}", self.preset, self.seed)));
        let bar = progress_bar(exp.schedule.cycles() as u64, self.quiet, "cycle");
        let summary = cqlarm::train::train(&exp, self.seed, &out, |p| {
            let m = p.metrics;
            bar.set_position(m.cycle as u64);
            let success = m.successes as f64 / m.trials.max(1) as f64;
            bar.set_message(format!("phase {}, success {success:.2}, {:.0}k agent steps/s", m.phase, p.agent_steps_per_second() / 1e3));
        })?;
        bar.finish_and_clear();
        eprintln!("wrote {}", out.display());
        emit(&serde_json::to_string_pretty(&summary).expect("serialisable"))
    }
}

impl SweepArgs {
    /// The plan (from the command line, or a Slurm job's plan file), then one of: its
    /// description (`--dry-run`), its Slurm job (`--slurm`), or the sweep itself.
    fn run(self) -> Result<(), Error> {
        let (plan, request) = match &self.from_plan {
            Some(path) => (cqlarm::sweep::Plan::from_job_file(path, self.shard)?, None),
            None => {
                let request = cqlarm::sweep::Request {
                    seeds: self.seeds.expect("clap requires --seeds without --from-plan"),
                    first_seed: self.first_seed,
                    variants: cqlarm::sweep::Request::variants(&self.presets, self.plan.as_deref())?,
                    scale: self.config.scale,
                    overrides: self.config.overrides(),
                    shard: self.shard,
                    checkpoint_every: self.checkpoint_every,
                };
                (cqlarm::sweep::Plan::build(&request)?, Some(request))
            }
        };
        if let Some(t) = self.threads {
            cqlarm::threads::global(t).map_err(|e| Error::Usage(format!("--{e}")))?;
        }
        if self.dry_run {
            return emit(&plan.dry_run(&self.out, request.as_ref())?);
        }
        if self.slurm.slurm {
            return emit(&self.slurm.prepare(&plan, &self.out, self.shard.is_some() || self.resume)?.join("\n"));
        }
        let stop = stop_on_signals()?;
        let bar = progress_bar(plan.learner_cycles(), self.quiet, "learner-cycles");
        let finish = cqlarm::sweep::watched(&plan, &self.out, self.resume, self.backend, None, &stop, |p| {
            bar.set_position(p.learner_cycles_done);
            bar.set_message(format!("{:.0}k agent steps/s", p.agent_steps_per_second() / 1e3));
            true
        })?;
        bar.finish_and_clear();
        let lines = finish.lines(&self.out);
        match finish {
            cqlarm::sweep::Finish::Done { summaries, .. } => {
                lines.iter().for_each(|l| eprintln!("{l}"));
                emit(cqlarm::sweep::summary::csv(&plan, &summaries).trim_end())
            }
            cqlarm::sweep::Finish::Stopped { .. } => {
                eprintln!("{}: continue with --resume", lines.join(" "));
                // 128 + SIGTERM: the status a scheduler expects of a job it asked to stop.
                Err(Error::Stopped)
            }
        }
    }
}

impl SlurmArgs {
    /// Writes (and with `--submit` submits) the job array; returns the lines to print.
    fn prepare(self, plan: &cqlarm::sweep::Plan, out: &Path, sharded_or_resumed: bool) -> Result<Vec<String>, Error> {
        if sharded_or_resumed {
            return Err(Error::Usage("--slurm shards the sweep itself: drop --shard and --resume".into()));
        }
        let job = cqlarm::sweep::slurm::Job {
            tasks: self.array_size.unwrap_or_else(|| plan.learners.len().min(16)),
            partition: self.partition,
            time: self.time,
            cpus_per_task: self.cpus_per_task,
        };
        let binary = std::env::current_exe().map_err(|source| Error::Process { what: "cannot find this program's path".into(), source })?;
        let out = std::path::absolute(out).map_err(|source| Error::Process { what: format!("--out {}", out.display()), source })?;
        Ok(cqlarm::sweep::slurm::prepare(&binary, plan, &out, &job, self.submit)?)
    }
}

impl RenderArgs {
    fn run(self) -> Result<(), Error> {
        use cqlarm::replay::{film, write_gif, Request, Stage};
        let stage = match (self.compare, self.untrained) {
            (true, _) => Stage::Both,
            (false, true) => Stage::Untrained,
            (false, false) => Stage::End,
        };
        let style = cqlarm::render::Style { size: self.size, ..Default::default() };
        let request = Request { run_dir: self.run_dir.clone(), task: self.task, episodes: self.episodes, start: self.start, stage, style };
        let film = film(&request)?;
        let out = self.out.unwrap_or_else(|| self.run_dir.join(format!("render-{}{}.gif", film.task, stage.suffix())));
        write_gif(&film, &out)?;
        emit(&film.lines(&out).join("\n"))
    }
}

/// A library error in the command line's words: the field it names is the flag that sets
/// it (`first_seed` is `--first-seed`, an override `set K=V` is `--set K=V`).
fn in_cli_terms(e: Error) -> Error {
    use cqlarm::experiment::ExperimentError as X;
    use cqlarm::sweep::SweepError as S;
    let flag = |field: &str| format!("--{}", field.replace('_', "-"));
    let text = match &e {
        Error::Sweep(S::Field { field, message }) => format!("{} {message}", flag(field)),
        Error::Sweep(S::Exists(dir)) => {
            format!("{dir} already holds a sweep (manifest.json): use --resume to continue it, or another --out")
        }
        Error::Experiment(x @ (X::NoSuchParameter { .. } | X::BadValue { .. } | X::NotKeyValue(_)))
        | Error::Sweep(S::Experiment(x @ (X::NoSuchParameter { .. } | X::BadValue { .. } | X::NotKeyValue(_)))) => format!("--{x}"),
        Error::Train(cqlarm::train::TrainError::Starts { .. })
        | Error::Replay(cqlarm::replay::ReplayError::Episodes { .. })
        | Error::Backend(cqlarm::engine::eval::BackendError::NotBuilt)
        | Error::Train(cqlarm::train::TrainError::Backend(cqlarm::engine::eval::BackendError::NotBuilt))
        | Error::Sweep(S::Backend(cqlarm::engine::eval::BackendError::NotBuilt)) => format!("--{e}"),
        _ => return e,
    };
    Error::Usage(text)
}

/// A flag that SIGTERM or SIGINT sets: each learner of the sweep stops at the end of its cycle. A second
/// signal ends the process at once (every file is written atomically, so all stay valid).
fn stop_on_signals() -> Result<std::sync::Arc<std::sync::atomic::AtomicBool>, Error> {
    use signal_hook::consts::{SIGINT, SIGTERM};
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for (signal, code) in [(SIGTERM, 143), (SIGINT, 130)] {
        signal_hook::flag::register_conditional_shutdown(signal, code, stop.clone())
            .map_err(|source| Error::Process { what: "cannot handle signals".into(), source })?;
        signal_hook::flag::register(signal, stop.clone())
            .map_err(|source| Error::Process { what: "cannot handle signals".into(), source })?;
    }
    Ok(stop)
}

/// `--size`: N (a square) or WxH.
fn frame_size(text: &str) -> Result<[u32; 2], String> {
    let bad = || format!("{text:?} is not a size: N or WxH, in pixels");
    let side = |t: &str| t.trim().parse::<u32>().map_err(|_| bad());
    match text.split_once(['x', 'X', '×']) {
        Some((w, h)) => Ok([side(w)?, side(h)?]),
        None => side(text).map(|n| [n, n]),
    }
}

/// Prints `text` and a newline to standard output; a closed pipe (`| head`) is not an error.
fn emit(text: &str) -> Result<(), Error> {
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Error::Stdout(e)),
        _ => Ok(()),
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

fn simulate_cmd(case: &Path, precision: Precision) -> Result<(), Error> {
    let loaded = simulate::load(case)?;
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
            return Ok(());
        }
        return Err(Error::Stdout(e));
    }
    match last {
        Some(line) if line.event == Some(simulate::EventLine::NonFinite) => Err(Error::NonFinite(line.period)),
        _ => Ok(()),
    }
}

fn world_cmd(path: Option<PathBuf>, png: Option<PathBuf>, svg: Option<PathBuf>) -> Result<(), Error> {
    let world = match &path {
        Some(p) => World::load(p)?,
        None => World::default(),
    };
    let arm = ArmParams::default();
    let mut report = vec![match &path {
        Some(p) => format!("world: {}", p.display()),
        None => "world: built-in default (cases/world.toml)".to_string(),
    }];
    report.extend(cqlarm::arm::analysis::check_world(&arm, &world, 500).lines());
    for target in png.iter().chain(svg.iter()) {
        cqlarm::report::world::draw_world(&arm, &world, target)?;
        report.push(format!("wrote {}", target.display()));
    }
    emit(&report.join("\n"))
}
