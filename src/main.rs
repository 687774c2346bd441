//! The `flyonic` command line: a thin skin over the library (see `cli/`).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
