//! The segment-sbu example, run as a user runs it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::process::Command;

fn fixtures() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/sbu")
}

#[test]
fn runs_on_the_shipped_recordings() {
    let out = Command::new(env!("CARGO_BIN_EXE_segment-sbu"))
        .arg(fixtures())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    // 28 recordings x 2 people, then one summary line per class.
    assert_eq!(text.lines().filter(|l| l.contains(" agent ")).count(), 56);
    let shake = text
        .lines()
        .find(|l| l.starts_with("shake-hands "))
        .unwrap();
    assert!(shake.contains(" 9 sequences"), "{shake}");
    let exchange = text.lines().find(|l| l.starts_with("hand-over ")).unwrap();
    assert!(exchange.contains("19 sequences"), "{exchange}");
}

#[test]
fn bad_input_names_file_line_and_field() {
    let dir = std::env::temp_dir().join(format!("sag-segment-sbu-test-{}", std::process::id()));
    let seq = dir.join("s01s02/05/001");
    std::fs::create_dir_all(&seq).unwrap();
    let good = std::fs::read_to_string(fixtures().join("s01s02/05/001/skeleton_pos.txt")).unwrap();
    let mut lines: Vec<String> = good.lines().map(str::to_owned).collect();
    lines[2] = lines[2].replacen("0.", "x.", 1);
    std::fs::write(seq.join("skeleton_pos.txt"), lines.join("\n")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_segment-sbu"))
        .arg(&dir)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(!out.status.success());
    assert!(err.contains("skeleton_pos.txt:3: field 2"), "{err}");

    let missing = Command::new(env!("CARGO_BIN_EXE_segment-sbu"))
        .arg("/nonexistent/sbu")
        .output()
        .unwrap();
    assert!(!missing.status.success());
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/sbu"));
}
