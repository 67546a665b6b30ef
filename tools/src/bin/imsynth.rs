//! The `imsynth` binary: see `imsynth::app`.

fn main() -> std::process::ExitCode {
    imsynth::app::main()
}
