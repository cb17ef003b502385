//! Project chores, run as `cargo xtask <task>` (the alias lives in
//! `.cargo/config.toml`). Kept free of dependencies so it builds in seconds.
//!
//! - `cargo xtask ci`: what CI runs: `cargo fmt --check`, clippy on every
//!   target with warnings as errors, rustdoc with warnings as errors, then
//!   the README's test command.
//! - `cargo xtask bench`: the criterion benches whose figures go into
//!   `docs/benchmarks.md`.
//! - `cargo xtask fuzz`: the robustness tests at length, in release:
//!   100 000 damaged files per reader and loader (the tests named
//!   `mutated_*`), then 10 000 generated inputs per other entry point
//!   (`arbitrary_*`). `cargo test` runs the same tests with a few hundred
//!   cases each.
#![allow(clippy::print_stdout)]

use std::process::{Command, ExitCode};

/// The README's test command; `.ci/run` runs the same.
const TEST: &[&str] = &["test", "--workspace", "--all-features", "--locked"];

fn cargo(args: &[&str]) -> Result<(), String> {
    cargo_with(args, &[])
}

/// `cargo args`, with `env` set for it alone.
fn cargo_with(args: &[&str], env: &[(&str, &str)]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_owned());
    let vars: String = env.iter().map(|(k, v)| format!("{k}={v} ")).collect();
    println!("$ {vars}cargo {}", args.join(" "));
    let status = Command::new(&cargo)
        .args(args)
        .envs(env.iter().copied())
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
        "--all-features",
        // The tests' profile: the proc macros and build scripts built for
        // clippy are then the ones the tests use.
        "--profile",
        "test",
        "--",
        "-D",
        "warnings",
    ])?;
    // The API documentation, broken links and all, as users read it.
    cargo_with(
        // The tests' profile, as for clippy: the dependencies it checked.
        &[
            "doc",
            "--workspace",
            "--no-deps",
            "--all-features",
            "--profile",
            "test",
        ],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )?;
    cargo(TEST)
}

fn bench() -> Result<(), String> {
    for krate in [
        "sag-dist",
        "sag-segment",
        "sag-skeleton",
        "sag-synth",
        "sag-learn",
        "sag-kinematics",
        "sag-control",
        "sag-sim",
        "sag-infer",
        "sag-run",
    ] {
        cargo(&["bench", "-p", krate])?;
    }
    Ok(())
}

fn fuzz() -> Result<(), String> {
    for (cases, filter) in [("100000", "mutated_"), ("10000", "arbitrary_")] {
        cargo_with(
            &["test", "--release", "--workspace", "--locked", "--", filter],
            &[("SAG_FUZZ_CASES", cases)],
        )?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    let result = match task.as_deref() {
        Some("ci") => ci(),
        Some("bench") => bench(),
        Some("fuzz") => fuzz(),
        _ => {
            eprintln!(
                "usage: cargo xtask <ci|bench|fuzz>\n  ci     fmt check, clippy -D warnings, tests\n  bench  criterion benches of every crate\n  fuzz   robustness tests at length (100 000 damaged files per reader)"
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
