//! The command line: the only module that touches files, prints, or picks exit codes.
//!
//! One struct per subcommand with a `run` method (cargo / nickel style). Exit codes: 0 ok,
//! 1 diagnostics with errors (or a failed check), 2 usage or IO errors.

mod bench;
mod compare;
#[cfg(test)]
mod fault_tests;
mod file_io;
mod grade;
mod lang;
mod load;
mod lock;
pub mod lsp;
mod outcome;
mod replay;
mod run;
mod safe_write;
mod serve;
mod sim;
mod slurm;
mod status;
mod watch;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use outcome::{CmdResult, FAILED, Failure, Format, OK, USAGE};

/// fcmsim: Fuzzy Cognitive Map behaviour graphs for e-puck swarms.
#[derive(Debug, Parser)]
#[command(name = "fcmsim", version, about, long_about = None, max_term_width = 100)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check graphs, worlds and experiments; report every diagnostic.
    Check(lang::CheckArgs),
    /// Format sources canonically (or check that they are).
    Fmt(lang::FmtArgs),
    /// List every lint with its code and documentation.
    Lints(lang::LintsArgs),
    /// Print a graph's compiled evaluation plan.
    Plan(lang::PlanArgs),
    /// Print a graph as Graphviz DOT.
    Graph(lang::GraphArgs),
    /// Run one trial and print each robot's results (a trial that reaches its time cap is a
    /// result too: exit 0); optionally trace it, view it, or re-run it on every save.
    Sim(sim::SimArgs),
    /// Draw a world (and a trace's robot paths) as SVG, the world alone as a viewer page, or a
    /// trace as an animated GIF (`--gif`), headless.
    Render(sim::RenderArgs),
    /// Turn a trace from `fcmsim sim --trace` into a self-contained replay page.
    Replay(replay::ReplayArgs),
    /// List every simulator parameter with unit, default, valid range and meaning.
    Params(replay::ParamsArgs),
    /// Measure simulation speed on the four-room world with the study's controller.
    Bench(bench::BenchArgs),
    /// Run an experiment: every trial of every condition, then the report.
    Run(run::RunArgs),
    /// Rebuild report and plots of a run directory from its trials.csv.
    Report(run::ReportArgs),
    /// Merge shard outputs into one run directory.
    Merge(run::MergeArgs),
    /// Serve editors: a language server over stdin and stdout (diagnostics as you type,
    /// hover, definition, references, rename, formatting, outline, completion).
    Lsp(lsp::LspArgs),
    /// Show a run directory's report and plots in the browser, each trial a link to its
    /// replay (re-run on demand from its seed).
    Serve(serve::ServeArgs),
    /// How far a run, its shards or a `run --slurm` job array has got, and whether `merge`
    /// would succeed (works while they run).
    Status(status::StatusArgs),
    /// Grade run folders against the study's published findings; several runs of one
    /// experiment (other `--seed`) show which verdicts flip.
    Grade(grade::GradeArgs),
    /// Compare new results with old ones (run folders, or folders of them paired by name):
    /// per condition, medians, Mann-Whitney p and Vargha-Delaney A; exit 1 when not equivalent.
    #[command(long_about = compare::LONG_ABOUT)]
    Compare(compare::CompareArgs),
}

/// Whether a panic is `print!` failing on a closed pipe (`fcmsim lints | head`).
fn closed_pipe(payload: &(dyn std::any::Any + Send)) -> bool {
    let text = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    text.contains("Broken pipe") || text.contains("os error 32")
}

/// Runs the command line and returns the process exit code.
///
/// Writing to a closed pipe ends the command quietly with exit 0, as a Unix filter's reader
/// closing early is not an error of ours: `print!` panics on it, and that one panic is
/// neither reported nor turned into exit 101.
pub fn main() -> ExitCode {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !closed_pipe(info.payload()) {
            default_hook(info);
        }
    }));
    match std::panic::catch_unwind(run_cli) {
        Ok(code) => code,
        Err(payload) if closed_pipe(payload.as_ref()) => ExitCode::from(OK),
        Err(payload) => std::panic::resume_unwind(payload),
    }
}

fn run_cli() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { USAGE } else { OK };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Check(a) => a.run(),
        Command::Fmt(a) => a.run(),
        Command::Lints(a) => a.run(),
        Command::Plan(a) => a.run(),
        Command::Graph(a) => a.run(),
        // `--watch` re-runs the command on every save: the loop lives in `watch`, above `sim`.
        Command::Sim(a) if a.watch => watch::watch(&a),
        Command::Sim(a) => a.run(),
        Command::Render(a) => a.run(),
        Command::Replay(a) => a.run(),
        Command::Params(a) => a.run(),
        Command::Bench(a) => a.run(),
        // `--slurm` writes a job array instead of running: it lives in `slurm`, above `run`.
        Command::Run(a) if a.slurm.slurm.is_some() => slurm::write(&a),
        Command::Run(a) => a.run(),
        Command::Report(a) => a.run(),
        Command::Merge(a) => a.run(),
        Command::Lsp(a) => a.run(),
        Command::Serve(a) => a.run(),
        Command::Status(a) => a.run(),
        Command::Grade(a) => a.run(),
        Command::Compare(a) => a.run(),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
