//! The `cqlarm` command line: parses arguments, calls the library, prints errors.

use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cqlarm::arm::{ArmParams, World};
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

fn main() -> ExitCode {
    match run(Cli::parse()) {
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
    }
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
    match &path {
        Some(p) => println!("world: {}", p.display()),
        None => println!("world: built-in default (examples/world.toml)"),
    }
    for (k, d) in world.destinations.iter().enumerate() {
        let solutions = world.free_ik_solutions(&arm, *d);
        let shown: Vec<String> = solutions.iter().map(|[a, b]| format!("({a:.3}, {b:.3})")).collect();
        println!(
            "D{} ({}, {}): {} collision-free inverse-kinematic solution(s) (θ1, θ2) {}",
            k + 1,
            d[0],
            d[1],
            solutions.len(),
            shown.join(" ")
        );
    }
    let starts = 500;
    let blocked = world.blocked_path_fraction(&arm, starts, 1);
    println!("straight joint-space paths from {starts} random starts blocked by obstacles: {:.1}%", 100.0 * blocked);
    for target in png.iter().chain(svg.iter()) {
        cqlarm::report::world::draw_world(&arm, &world, target).map_err(|e| e.to_string())?;
        println!("wrote {}", target.display());
    }
    Ok(ExitCode::SUCCESS)
}
