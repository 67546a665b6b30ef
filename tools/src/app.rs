//! The `imsynth` program: parse the arguments, run the command, and report a failure as one
//! line with its exit code (DESIGN §8).
//!
//! Every failure prints exactly one line, `imsynth: error: <message>`, on stderr and exits with
//! the code of [`ExitStatus`]: 1 a comparison failed (`diff`, `reference --check`), 2 usage
//! errors (clap's included), 65 bad input data, 69 no Vulkan device or feature, 70 internal,
//! 74 I/O, 75 GPU timeout or device lost. A panic is caught, reported as an internal error on
//! that one line (no backtrace) and exits 70.

use std::ffi::OsString;
use std::process::ExitCode;
use std::sync::Mutex;

use clap::error::ErrorKind;
use clap::FromArgMatches;
use imsynth_scene::io::atomic_write::remove_pending_temporaries_then;
use imsynth_scene::Error;

use crate::cli::{Cli, Command};
use crate::exit::{exit_status, ExitStatus};

/// Runs a parsed command line under the host memory budget (`IMSYNTH_MEMORY_BUDGET`, else the
/// available memory: `imsynth_scene::memory`); the status is 0, or 1 for a failed comparison.
///
/// # Errors
/// Whatever the command fails with, or a bad `IMSYNTH_MEMORY_BUDGET` (2); [`exit_status`]
/// gives the exit code.
pub fn run(cli: &Cli) -> Result<ExitStatus, Error> {
    imsynth_scene::memory::apply_budget_from_environment()?;
    match &cli.command {
        Command::Render(args) => crate::commands::render::render(args).map(|()| ExitStatus::Ok),
        Command::Devices => crate::commands::devices::devices().map(|()| ExitStatus::Ok),
        Command::Profile(args) => crate::commands::profile::profile(args).map(|()| ExitStatus::Ok),
        Command::Diff(args) => crate::commands::diff::diff(args),
        Command::Reference(args) => crate::commands::reference::reference(args),
        Command::Mesh(args) => {
            let triangles = crate::commands::mesh::mesh(
                &args.kind,
                &args.params,
                &args.out,
                std::path::Path::new(""),
            )?;
            println!("wrote {} ({triangles} triangles)", args.out.display());
            Ok(ExitStatus::Ok)
        }
        Command::Deform(args) => crate::commands::deform::deform(args).map(|()| ExitStatus::Ok),
        Command::View(args) => crate::commands::view::view(args).map(|()| ExitStatus::Ok),
        Command::Dmc(args) => crate::commands::dmc::dmc(args).map(|()| ExitStatus::Ok),
        Command::Image(args) => crate::commands::image::image(args).map(|()| ExitStatus::Ok),
    }
}

/// Prints the one error line.
fn report(message: &str) {
    eprintln!(
        "imsynth: error: {}",
        message.split_whitespace().collect::<Vec<_>>().join(" ")
    );
}

/// clap's multi-line error as one line: the error, any tip, and the usage.
fn clap_one_line(e: &clap::Error) -> String {
    let text = e.to_string();
    let mut lines = text.lines().map(str::trim).filter(|l| !l.is_empty());
    let first = lines.next().unwrap_or("invalid command line");
    let mut out = first.strip_prefix("error: ").unwrap_or(first).to_string();
    // What follows the first line: the list it announces (the missing arguments, say), a tip,
    // the usage; "For more information" is dropped.
    let mut listed = Vec::new();
    for line in lines {
        if let Some(tip) = line.strip_prefix("tip: ") {
            out.push_str(&format!("; {tip}"));
        } else if let Some(usage) = line.strip_prefix("Usage: ") {
            out.push_str(&format!("; usage: {usage}"));
        } else if !line.starts_with("For more information") {
            listed.push(line);
        }
    }
    if !listed.is_empty() {
        let first = out.find("; ").unwrap_or(out.len());
        out.insert_str(first, &format!(" {}", listed.join(", ")));
    }
    out
}

/// The last panic's message and location, recorded by the silent panic hook.
static PANIC_MESSAGE: Mutex<Option<String>> = Mutex::new(None);

/// Replaces the panic hook with one that only records the message, so a panic prints no
/// backtrace; [`main`] reports it as one line.
fn install_quiet_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let what = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let place = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        if let Ok(mut slot) = PANIC_MESSAGE.lock() {
            *slot = Some(format!("{what}{place}"));
        }
    }));
}

/// The whole program: parse `args` (the first is the program name), run, report.
#[must_use]
pub fn main_with(args: impl IntoIterator<Item = OsString>) -> ExitCode {
    install_quiet_panic_hook();
    let parsed = crate::cli::command()
        .try_get_matches_from(args)
        .and_then(|matches| Cli::from_arg_matches(&matches));
    let cli = match parsed {
        Ok(cli) => cli,
        Err(e) => {
            return match e.kind() {
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
                    // Help and version go to stdout and are no error.
                    let _ = e.print();
                    ExitCode::SUCCESS
                }
                ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
                    // No command: the error line, then the help, both on stderr.
                    report("no command given (the commands are listed below)");
                    eprint!("\n{}", e.render());
                    ExitCode::from(ExitStatus::Usage.code())
                }
                _ => {
                    report(&clap_one_line(&e));
                    ExitCode::from(ExitStatus::Usage.code())
                }
            };
        }
    };
    let status = match std::panic::catch_unwind(|| run(&cli)) {
        Ok(Ok(status)) => status,
        Ok(Err(e)) => {
            report(&e.to_string());
            exit_status(&e)
        }
        Err(_) => {
            let message = PANIC_MESSAGE
                .lock()
                .ok()
                .and_then(|m| m.clone())
                .unwrap_or_default();
            report(&Error::Internal(format!("panic: {message}")).to_string());
            ExitStatus::Internal
        }
    };
    ExitCode::from(status.code())
}

/// SIGINT and SIGTERM end the process with 128 + the signal's number (the shell's
/// convention) after removing the temporary files of the writes under way, so an interrupted
/// run leaves its outputs as they were and nothing beside them. The handler runs on a thread
/// of its own (signal-hook's iterator), not in the signal's context.
fn install_signal_handler() {
    use signal_hook::consts::{SIGINT, SIGTERM};
    // Should the handler not install, the signals keep their default action (the process
    // ends, possibly leaving a temporary file): no reason to refuse the command.
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            remove_pending_temporaries_then(|_| std::process::exit(128 + signal));
        }
    });
}

/// [`main_with`] on the process's arguments, with the SIGINT and SIGTERM handler installed.
#[must_use]
pub fn main() -> ExitCode {
    install_signal_handler();
    main_with(std::env::args_os())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[test]
    fn clap_errors_fold_into_one_line() {
        let e = Cli::try_parse_from(["imsynth", "render", "--widht", "3"]).unwrap_err();
        let line = clap_one_line(&e);
        assert!(!line.contains('\n'));
        assert!(
            line.contains("--widht") && line.contains("usage: imsynth render"),
            "{line}"
        );
        // The arguments clap lists after its first line stay in the message.
        let e = Cli::try_parse_from(["imsynth", "mesh", "sphere"]).unwrap_err();
        let line = clap_one_line(&e);
        assert!(
            line.starts_with("the following required arguments were not provided: --out <OUT>;"),
            "{line}"
        );
    }
}
