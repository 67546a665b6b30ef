//! imsynth: the command line (DESIGN §1, §8) on top of the scene library `imsynth_scene`.
//!
//! [`app`] is the program (parse, run, report), [`cli`] parses the arguments (clap, with its own value types mapped into the library's),
//! [`commands`] holds one module per subcommand, [`run`] the services they share (progress,
//! device choice, validation check), [`exit`] the exit codes, and [`profile_report`] and
//! [`trace_json`] the profiler's report and trace writer.

pub mod app;
pub mod cli;
pub mod commands;
pub mod exit;
pub mod profile_report;
pub mod run;
pub mod trace_json;
