//! The `cemdem` command line.

use cemdem::cli::{Cli, Command, bench, calibrate, design, ensemble, run, sn, study, twin};
use clap::Parser;

fn main() {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(a) => run::execute(a),
        Command::Bench(a) => bench::execute(a),
        Command::Sn(a) => sn::execute(a),
        Command::Study(a) => study::execute(a),
        Command::Ensemble(a) => ensemble::execute(a),
        Command::Calibrate(a) => calibrate::execute(a),
        Command::Twin(a) => twin::execute(a),
        Command::Design(a) => design::execute(a),
        Command::Report(a) => design::execute_report(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(if e.is_input() { 2 } else { 1 });
    }
}
