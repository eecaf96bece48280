//! The command-line interface (SPEC §6): raw flags are parsed by clap, turned into a validated
//! configuration, then handed to library code. Errors print as one line naming the file, key or
//! flag, with exit code 2; a panic never reaches the user for bad input.

mod args;
mod commands;
mod meco_input;
mod study_cmds;
mod surrogate_cmds;
mod sweep_cmd;

use clap::Parser;
use std::process::ExitCode;

pub use args::{Cli, Command};

/// Exit code for bad input and failed commands.
pub const EXIT_ERROR: u8 = 2;

/// Run the program with the process arguments; returns the exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { EXIT_ERROR } else { 0 };
            if e.use_stderr() {
                // One line: clap's first line carries the flag and the problem.
                let msg = e.to_string();
                let first = msg.lines().next().unwrap_or("invalid arguments");
                eprintln!("{first}");
                let hint = msg
                    .lines()
                    .find(|l| l.starts_with("For more information"))
                    .map(str::trim);
                if let Some(h) = hint {
                    eprintln!("{h}");
                }
            } else {
                let _ = e.print();
            }
            return ExitCode::from(code);
        }
    };
    match commands::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", one_line(&chain_text(&e)));
            ExitCode::from(EXIT_ERROR)
        }
    }
}

/// The error and its causes joined by `: `, leaving out a cause whose text the message
/// already holds (an error that prints its source itself would otherwise repeat it).
fn chain_text(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if !msg.contains(&c) {
            if !msg.is_empty() {
                msg.push_str(": ");
            }
            msg.push_str(&c);
        }
    }
    msg
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
