//! Project chores, run as `cargo xtask <task>` (the alias lives in
//! `.cargo/config.toml`). Kept free of dependencies so it builds in seconds.
//!
//! - `cargo xtask ci`: what CI runs: `cargo fmt --check`, clippy on every
//!   target with warnings as errors, then the README's test command.
//! - `cargo xtask bench`: the criterion benches whose figures go into
//!   `docs/benchmarks.md`.
#![allow(clippy::print_stdout)]

use std::process::{Command, ExitCode};

/// The README's test command; `.ci/run` runs the same.
const TEST: &[&str] = &["test", "--workspace", "--locked"];

fn cargo(args: &[&str]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    println!("$ cargo {}", args.join(" "));
    let status = Command::new(&cargo)
        .args(args)
        .status()
        .map_err(|e| format!("could not run {cargo}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`cargo {}` failed ({status})", args.join(" ")))
    }
}

fn ci() -> Result<(), String> {
    cargo(&["fmt", "--all", "--check"])?;
    cargo(&[
        "clippy",
        "--workspace",
        "--all-targets",
        "--",
        "-D",
        "warnings",
    ])?;
    cargo(TEST)
}

fn bench() -> Result<(), String> {
    cargo(&["bench", "-p", "sag-dist"])?;
    cargo(&["bench", "-p", "sag-segment"])?;
    cargo(&["bench", "-p", "sag-skeleton"])?;
    cargo(&["bench", "-p", "sag-synth"])
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    let result = match task.as_deref() {
        Some("ci") => ci(),
        Some("bench") => bench(),
        _ => {
            eprintln!(
                "usage: cargo xtask <ci|bench>\n  ci     fmt check, clippy -D warnings, tests\n  bench  criterion benches of every crate"
            );
            return ExitCode::from(2);
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}
