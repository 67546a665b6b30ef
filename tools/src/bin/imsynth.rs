//! The `imsynth` binary: see `imsynth::cli`.

fn main() -> std::process::ExitCode {
    imsynth::cli::main()
}
