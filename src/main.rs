//! The `cdpr` command line. `cdpr --help` lists the commands; they live in the library
//! (`cdpr::cli`, feature `cli`).

use std::io::Write;
use std::process::ExitCode;

use clap::Parser;

use cdpr::cli::{Cli, report, run};

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli.command) {
        Ok(text) => {
            // A closed pipe (`cdpr ... | head`) is not an error of ours.
            let mut out = std::io::stdout().lock();
            let _ = writeln!(out, "{text}");
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("{}", report(&error));
            ExitCode::from(2)
        }
    }
}
