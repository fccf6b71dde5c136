//! The `mctspo` command line: parse the arguments ([`cli`]), call the library, print.
//! Every decision (which runs, what a run or sweep exits with, what a signal does) is the
//! library's, where the Python package and the tests reach it too.

use std::process::ExitCode;

use clap::Parser;

/// A line on stderr that never panics (a closed stderr stops the process as SIGPIPE
/// would; see `mctspo::stderr`).
macro_rules! note {
    ($($arg:tt)*) => {
        mctspo::stderr::line(&format!($($arg)*))
    };
}

mod cli;

fn main() -> ExitCode {
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_end(&e),
    };
    match cli::dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            note!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

/// Where clap ends the program itself: help and version go through [`emit_text`], so a
/// full or closed stdout is reported (or ends quietly) as for every other output; a
/// missing command is one `error:` line; a usage error is clap's `error:` line and usage.
fn clap_end(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            emit_text(&e.render().to_string());
            ExitCode::SUCCESS
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            note!("error: a command is required (`mctspo --help` lists them)");
            ExitCode::from(2)
        }
        _ => {
            note!("{}", e.render().to_string().trim_end());
            ExitCode::from(2)
        }
    }
}

/// Prints one line on stdout. A reader that has gone (`| head -1`) ends the program
/// quietly with the status a process killed by SIGPIPE has, never a panic.
fn emit(line: &str) {
    emit_text(&format!("{line}\n"));
}

/// As [`emit`], for text that brings its own line ends.
fn emit_text(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(141);
        }
        note!("error: cannot write to stdout: {e}");
        std::process::exit(2);
    }
}
