//! The `cemdem` command line.

use cemdem::cli::{Cli, Command, bench, calibrate, design, ensemble, run, sn, study, twin};
use clap::error::ErrorKind;
use clap::{CommandFactory, FromArgMatches};

fn main() {
    // A value such as `--threads -1` is read as the value it is (and refused for its range),
    // not as an unknown flag.
    let negatives = |a: clap::Arg| {
        let takes = a.get_action().takes_values();
        a.allow_negative_numbers(takes)
    };
    let command = Cli::command().mut_subcommands(|sub| sub.mut_args(negatives));
    let cli = match command
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m))
    {
        Ok(c) => c,
        Err(e)
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) =>
        {
            e.exit()
        }
        Err(e) => {
            // One line: what was wrong with which argument (clap's usage hint dropped).
            let text = e.to_string();
            eprintln!("{}", text.lines().next().unwrap_or("error: bad arguments"));
            std::process::exit(2);
        }
    };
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
