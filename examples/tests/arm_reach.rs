//! The arm-reach example, run as a user runs it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;

#[test]
fn drives_the_arm_around_the_person_and_draws_it() {
    let out = std::env::temp_dir().join(format!("sag-arm-reach-{}.svg", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_arm-reach"))
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = String::from_utf8(run.stdout).unwrap();
    // Clearance never below the safety distance.
    let line = text
        .lines()
        .find(|l| l.starts_with("smallest clearance"))
        .unwrap();
    let clearance: f64 = line.split_whitespace().nth(8).unwrap().parse().unwrap();
    assert!(clearance >= 0.05 - 1e-9, "{line}");
    // Most targets are reached to within 5 cm.
    let reached = text
        .lines()
        .filter(|l| l.starts_with("target "))
        .filter(|l| l.split_whitespace().nth(3).unwrap().parse::<f64>().unwrap() < 0.05)
        .count();
    assert!(reached >= 4, "{text}");
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(
        svg.starts_with("<svg")
            && svg.contains("side view")
            && svg.contains("top view")
            && svg.contains("<polyline")
    );
    std::fs::remove_file(out).unwrap();
}
