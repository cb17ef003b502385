//! The `sag` program, run as a user runs it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sag"))
        .args(args)
        .output()
        .unwrap()
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sag-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout.clone()).unwrap()
}

/// The names of the files in `dir`, sorted.
fn file_names(dir: &Path) -> Vec<String> {
    files(dir)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect()
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn synth_is_reproducible_and_the_sample_matches_the_fixture() {
    let (a, b) = (tmp("synth-a"), tmp("synth-b"));
    for d in [&a, &b] {
        ok(&sag(&[
            "synth",
            "--category",
            "shake-hands",
            "--scenario",
            "1",
            "--count",
            "2",
            "--seed",
            "7",
            "--out",
            d.to_str().unwrap(),
        ]));
    }
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(fa.len(), 2);
    for (x, y) in fa.iter().zip(&fb) {
        assert_eq!(std::fs::read(x).unwrap(), std::fs::read(y).unwrap());
    }
    let s = tmp("sample");
    ok(&sag(&["synth", "--sample", "--out", s.to_str().unwrap()]));
    let committed = files(&fixtures().join("synth"))
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "sagseq"))
        .collect::<Vec<_>>();
    let fresh = files(&s);
    assert_eq!(committed.len(), 14);
    assert_eq!(fresh.len(), 14);
    for (x, y) in committed.iter().zip(&fresh) {
        assert_eq!(x.file_name(), y.file_name());
        assert!(
            std::fs::read(x).unwrap() == std::fs::read(y).unwrap(),
            "{} differs",
            x.display()
        );
    }
    let bad = sag(&[
        "synth",
        "--category",
        "pull-up",
        "--scenario",
        "4",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("scenarios 1 to 3"));
    for d in [a, b, s] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn convert_then_inspect_real_recordings() {
    let out = tmp("convert");
    let text = ok(&sag(&[
        "convert",
        "--from",
        "sbu",
        fixtures().join("sbu").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(text.contains("converted 28 sequences"), "{text}");
    assert_eq!(files(&out).len(), 28);
    let ntu = ok(&sag(&[
        "convert",
        "--from",
        "ntu",
        fixtures().join("ntu").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(ntu.contains("converted 1 sequences"), "{ntu}");
    let json = ok(&sag(&["inspect", "--json", out.to_str().unwrap()]));
    let rows: Vec<serde_json::Value> = json
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 29);
    let shakes: Vec<&serde_json::Value> = rows
        .iter()
        .filter(|r| r["category"] == "shake-hands" && r["fps"] == 15.0)
        .collect();
    assert_eq!(shakes.len(), 9);
    // Right hands meet in most handshakes.
    let met = shakes
        .iter()
        .filter(|r| {
            let hands = r["grounding"]["Ok"]["hands"].as_array().unwrap();
            let rr = hands
                .iter()
                .find(|h| h["pair"] == "agent 1 right - agent 2 right")
                .unwrap();
            rr["min_distance_m"].as_f64().unwrap() < 0.15
        })
        .count();
    assert!(met >= 6, "{met}/9");
    assert_eq!(shakes[0]["fps"], 15.0);
    assert_eq!(shakes[0]["joints"].as_array().unwrap().len(), 15);
    // One vocabulary: every SBU handshake is `shake-hands`, and the
    // dataset's own class stays in `source`.
    assert!(shakes.iter().all(|r| {
        r["source"]
            .as_str()
            .unwrap()
            .contains("class 05 shaking hands")
    }),);
    let ntu = rows
        .iter()
        .find(|r| r["category"] == "shake-hands" && r["fps"] == 30.0)
        .unwrap();
    assert!(ntu["source"].as_str().unwrap().contains("A058 handshaking"));
    assert_eq!(ntu["fps"], 30.0);
    assert_eq!(ntu["joints"].as_array().unwrap().len(), 25);
    // The text form names every part of the summary.
    let text = ok(&sag(&[
        "inspect",
        out.join("s01s02_05_001.sagseq").to_str().unwrap(),
    ]));
    for part in [
        "frames at 15 fps",
        "untracked",
        "bones",
        "arm angles",
        "closest hands",
        "base distance",
    ] {
        assert!(text.contains(part), "missing {part:?} in\n{text}");
    }
    std::fs::remove_dir_all(out).unwrap();
}

#[test]
fn bad_input_exits_non_zero_with_the_error() {
    let d = tmp("bad");
    std::fs::create_dir_all(&d).unwrap();
    let f = d.join("broken.sagseq");
    std::fs::write(
        &f,
        "sag-sequence 1\nname x\ncategory c\nsource s\nfps abc\n",
    )
    .unwrap();
    let out = sag(&["inspect", f.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("broken.sagseq:5: fps:"), "{err}");
    let out = sag(&["inspect", "/nonexistent/file.sagseq"]);
    assert!(!out.status.success());
    let help = ok(&sag(&["--help"]));
    for cmd in ["synth", "convert", "inspect", "learn", "show"] {
        assert!(help.contains(cmd));
    }
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn learn_joins_the_still_stretches_of_the_agents_named() {
    // `--merge-still 2` sets LearnConfig::merge_still for agent 2 only,
    // which the grammar's provenance records; an agent other than 1 or 2
    // is refused.
    let d = tmp("still");
    std::fs::create_dir_all(&d).unwrap();
    let sbu = fixtures().join("sbu");
    let learn = |extra: &[&str], out: &str| {
        let mut args = vec![
            "learn",
            "--category",
            "shake-hands",
            "--data",
            sbu.to_str().unwrap(),
            "--restarts",
            "1",
            "--out",
        ];
        let path = d.join(out);
        let path = path.to_str().unwrap().to_owned();
        args.push(&path);
        args.extend_from_slice(extra);
        (sag(&args), path)
    };
    let notes = |path: &str| -> String {
        let g: sag_aog::Grammar =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        g.provenance.notes
    };
    let (out, path) = learn(&["--merge-still", "2"], "joined.json");
    ok(&out);
    assert!(
        notes(&path).contains("still stretches joined [false, true]"),
        "{}",
        notes(&path)
    );
    let (out, path) = learn(&[], "plain.json");
    ok(&out);
    assert!(notes(&path).contains("still stretches joined [false, false]"));
    let (out, _) = learn(&["--merge-still", "3"], "bad.json");
    assert!(!out.status.success());
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn learn_then_show_a_grammar_from_real_recordings() {
    // The README's main job, as written there.
    let d = tmp("learn");
    std::fs::create_dir_all(&d).unwrap();
    let g = d.join("shake-hands.json");
    let sbu = fixtures().join("sbu");
    let text = ok(&sag(&[
        "learn",
        "--category",
        "shake-hands",
        "--data",
        sbu.to_str().unwrap(),
        "--out",
        g.to_str().unwrap(),
    ]));
    assert!(
        text.contains("learned shake-hands from 9 sequences"),
        "{text}"
    );
    let dot = d.join("g.dot");
    let shown = ok(&sag(&[
        "show",
        g.to_str().unwrap(),
        "--dot",
        dot.to_str().unwrap(),
    ]));
    assert!(
        shown.contains("holding: agent 2's right hand - agent 1's right hand"),
        "{shown}"
    );
    assert!(shown.contains("atomic actions of agent 2"));
    assert!(
        std::fs::read_to_string(&dot)
            .unwrap()
            .starts_with("digraph")
    );
    // --report says how many restarts agree on each relation attribute.
    let report = ok(&sag(&[
        "learn",
        "--category",
        "shake-hands",
        "--data",
        sbu.to_str().unwrap(),
        "--report",
        "--out",
        d.join("r.json").to_str().unwrap(),
    ]));
    assert!(
        report.contains("3 restarts of the joint sub-task stage"),
        "{report}"
    );
    assert!(
        report.contains("holding: agent 2's right hand - agent 1's right hand: ")
            && report.contains("restarts (in the grammar)"),
        "{report}"
    );
    // The same command gives the same grammar.
    let g2 = d.join("again.json");
    ok(&sag(&[
        "learn",
        "--category",
        "shake-hands",
        "--data",
        sbu.to_str().unwrap(),
        "--out",
        g2.to_str().unwrap(),
    ]));
    assert_eq!(std::fs::read(&g).unwrap(), std::fs::read(&g2).unwrap());
    // A category that is not there names the ones that are.
    let bad = sag(&[
        "learn",
        "--category",
        "hugging",
        "--data",
        sbu.to_str().unwrap(),
        "--out",
        g2.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(
        err.contains("shake-hands (9)") && err.contains("hand-over (19)"),
        "{err}"
    );
    // A damaged grammar file is refused with its line and column.
    let text = std::fs::read_to_string(&g).unwrap();
    std::fs::write(&g2, &text[..text.len() / 3]).unwrap();
    let bad = sag(&["show", g2.to_str().unwrap()]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("again.json:"));
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn learn_several_categories_at_once_into_a_folder() {
    let d = tmp("learn-many");
    let synth = fixtures().join("synth");
    let text = ok(&sag(&[
        "learn",
        "--category",
        "shake-hands,pull-up",
        "--data",
        synth.to_str().unwrap(),
        "--restarts",
        "1",
        "--out",
        d.to_str().unwrap(),
    ]));
    assert!(
        text.contains("learned shake-hands from 2 sequences"),
        "{text}"
    );
    assert!(text.contains("learned pull-up from 3 sequences"), "{text}");
    assert!(text.contains("learned 2 of 2 categories"), "{text}");
    let names: Vec<String> = files(&d)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["pull-up.json", "shake-hands.json"]);
    // Each is the grammar learning that category alone gives.
    let alone = d.join("alone.json");
    ok(&sag(&[
        "learn",
        "--category",
        "pull-up",
        "--data",
        synth.to_str().unwrap(),
        "--restarts",
        "1",
        "--out",
        alone.to_str().unwrap(),
    ]));
    assert_eq!(
        std::fs::read(&alone).unwrap(),
        std::fs::read(d.join("pull-up.json")).unwrap()
    );
    std::fs::remove_file(&alone).unwrap();
    // `all` takes every category the folder holds.
    let all = d.join("all");
    let text = ok(&sag(&[
        "learn",
        "--category",
        "all",
        "--data",
        synth.to_str().unwrap(),
        "--restarts",
        "1",
        "--out",
        all.to_str().unwrap(),
    ]));
    assert!(text.contains("learned 5 of 5 categories"), "{text}");
    assert_eq!(files(&all).len(), 5);
    let shown = ok(&sag(&[
        "show",
        all.join("hand-over.json").to_str().unwrap(),
    ]));
    assert!(shown.contains("grammar of hand-over"), "{shown}");
    std::fs::remove_dir_all(d).unwrap();
}

#[test]
fn learn_with_actions_auto_says_the_sizes_it_chose_and_learns_at_them() {
    let d = tmp("learn-auto");
    std::fs::create_dir_all(&d).unwrap();
    let synth = fixtures().join("synth");
    let out = d.join("hand-over.json");
    let learn_at = |actions: &str, out: &Path| -> String {
        ok(&sag(&[
            "learn",
            "--category",
            "hand-over",
            "--data",
            synth.to_str().unwrap(),
            "--restarts",
            "1",
            "--actions",
            actions,
            "--out",
            out.to_str().unwrap(),
        ]))
    };
    let text = learn_at("auto", &out);
    let line = text
        .lines()
        .find(|l| l.starts_with("hand-over: "))
        .unwrap_or_else(|| panic!("{text}"));
    // "hand-over: K1 atomic actions for agent 1 (BIC 5: .., 8: ..), K2 for
    // agent 2 (BIC 5: .., 8: .., 12: ..)": the sizes tried, from 5 up while
    // the criterion fell; the size kept has the lowest, and the walk went one
    // size past it unless it is the last.
    let chosen_and_tried = |part: &str| -> usize {
        let k: usize = part.split(' ').next().unwrap().parse().unwrap();
        let list = &part[part.find("(BIC ").unwrap() + 5..];
        let list = &list[..list.find(')').unwrap_or(list.len())];
        let tried: Vec<(usize, f64)> = list
            .split(", ")
            .map(|kv| {
                let (k, b) = kv.split_once(": ").unwrap();
                (k.parse().unwrap(), b.parse().unwrap())
            })
            .collect();
        let sizes: Vec<usize> = tried.iter().map(|t| t.0).collect();
        assert_eq!(sizes[..], [5, 8, 12, 16][..sizes.len()], "{part}");
        let at = sizes.iter().position(|&s| s == k).unwrap();
        assert!(
            tried.iter().all(|t| t.0 == k || t.1 > tried[at].1),
            "{part}"
        );
        assert!(at + 1 == sizes.len() - 1 || k == 16, "{part}");
        k
    };
    let rest = &line["hand-over: ".len()..];
    let (one, two) = rest.split_once("), ").unwrap_or_else(|| panic!("{line}"));
    let (k1, k2) = (chosen_and_tried(one), chosen_and_tried(two));
    let g: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(g["actions"][0].as_array().unwrap().len(), k1);
    assert_eq!(g["actions"][1].as_array().unwrap().len(), k2);
    // The grammar is the one learned at those sizes.
    let fixed = d.join("fixed.json");
    if k1 == k2 {
        learn_at(&k1.to_string(), &fixed);
        // The same grammar but for the provenance saying how the sizes came.
        let read = |p: &Path| -> serde_json::Value {
            let mut g: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
            let notes = g["provenance"]["notes"].as_str().unwrap().to_owned();
            g["provenance"]["notes"] = notes
                .replace(" (chosen by BIC from [5, 8, 12, 16])", "")
                .into();
            g
        };
        assert!(
            std::fs::read_to_string(&out)
                .unwrap()
                .contains("chosen by BIC")
        );
        assert!(
            read(&fixed) == read(&out),
            "not the grammar learned at {k1}"
        );
    }
    for bad in [vec!["--actions", "1"], vec!["--actions", "many"]] {
        let mut args = vec!["learn", "--category", "hand-over", "--data"];
        args.push(synth.to_str().unwrap());
        args.extend(bad.iter().copied());
        args.extend(["--out", fixed.to_str().unwrap()]);
        assert!(!sag(&args).status.success(), "{bad:?} accepted");
    }
    // The recogniser compares grammars of one size: auto is refused there,
    // before anything is learned or written.
    let e = sag(&[
        "learn",
        "--category",
        "all",
        "--data",
        synth.to_str().unwrap(),
        "--actions",
        "auto",
        "--recognizer",
        "--out",
        d.join("rec").to_str().unwrap(),
    ]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("--actions auto and --recognizer"));
    assert!(!d.join("rec").exists());
    let _ = std::fs::remove_dir_all(d);
}

#[test]
fn a_closed_output_ends_the_program_quietly() {
    // `sag inspect --json fixtures/ | head -1`: the reader goes away after
    // the first line. The program must end with success and no panic.
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    for args in [vec!["inspect", "--json"], vec!["inspect"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_sag"))
            .args(&args)
            .arg(fixtures().join("sbu"))
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        assert!(!first.is_empty());
        // The reading end is dropped here; the rest of the output has nowhere to go.
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{args:?}: {:?} {err}", out.status);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{err}"
        );
    }
}

#[test]
fn replay_writes_the_documented_files_and_keys() {
    let dir = tmp("replay");
    let file = fixtures().join("synth/hand-over-s1-000.sagseq");
    let out = sag(&[
        "replay",
        file.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--stall-at",
        "1.0",
        "--stall-for",
        "0.5",
    ]);
    let text = ok(&out);
    assert!(text.contains("mean joint-angle difference"), "{text}");
    let names: Vec<String> = files(&dir)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["recording.jsonl", "run.gif", "run.svg", "summary.json"],
        "nothing partial is left behind"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "mean_joint_angle_difference",
        "min_clearance",
        "limit_interventions",
        "steps",
        "stalls_held",
    ] {
        assert!(
            summary.get(key).is_some(),
            "summary.json lacks {key}: {summary}"
        );
    }
    let stall = &summary["stalls_held"][0];
    assert!(
        stall["held_after"].as_f64().unwrap() <= 0.2 + 1e-9,
        "{stall}"
    );
    let rec = std::fs::read_to_string(dir.join("recording.jsonl")).unwrap();
    let first: serde_json::Value = serde_json::from_str(rec.lines().next().unwrap()).unwrap();
    assert!(first["t"].is_number());
    assert!(first["robot"]["joints"]["right_s0"].is_number());
    assert!(first["robot"]["commanded"]["left_e1"].is_number());
    assert_eq!(first["robot"]["base"].as_array().unwrap().len(), 3);
    assert_eq!(first["human"]["head"].as_array().unwrap().len(), 3);
    assert_eq!(first["cup"].as_array().unwrap().len(), 3);
    assert!(first["interventions"].is_array());
    assert_eq!(
        rec.lines().count(),
        summary["steps"].as_u64().unwrap() as usize
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replay_of_a_missing_file_names_it_and_writes_nothing() {
    let dir = tmp("replay-missing");
    let out = sag(&["replay", "no/such.sagseq", "--out", dir.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.sagseq"));
    assert!(!dir.exists());
}

#[test]
fn run_writes_the_documented_files_keys_and_choices() {
    // The README's path: a grammar from the shipped SBU handshakes, then
    // the robot against one of their humans.
    let dir = tmp("run");
    std::fs::create_dir_all(&dir).unwrap();
    let grammar = dir.join("shake-hands.json");
    ok(&sag(&[
        "learn",
        "--category",
        "shake-hands",
        "--data",
        fixtures().join("sbu").to_str().unwrap(),
        "--out",
        grammar.to_str().unwrap(),
    ]));
    let out_dir = dir.join("run");
    let human = fixtures().join("sbu/s04s03/05/001/skeleton_pos.txt");
    let run = |out: &Path, more: &[&str]| {
        let mut args = vec![
            "run",
            "--grammar",
            grammar.to_str().unwrap(),
            "--human",
            human.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(more);
        sag(&args)
    };
    let text = ok(&run(&out_dir, &[]));
    assert!(text.contains("decisions at 5 per second"), "{text}");
    let names: Vec<String> = files(&out_dir)
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["recording.jsonl", "run.gif", "run.svg", "summary.json"]
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["category"], "shake-hands");
    assert!(summary["contact"].is_boolean(), "{summary}");
    assert!(summary["contact_seconds"].is_number());
    assert!(summary["cup_taken"].is_null());
    assert!(summary["step_time_median_s"].as_f64().unwrap() > 0.0);
    assert!(
        summary["step_time_p99_s"].as_f64().unwrap()
            >= summary["step_time_median_s"].as_f64().unwrap()
    );
    assert!(summary["mean_joint_angle_difference"].is_number());
    let rec = std::fs::read_to_string(out_dir.join("recording.jsonl")).unwrap();
    let choices: Vec<serde_json::Value> = rec
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter_map(|v| v.get("choice").cloned())
        .collect();
    assert_eq!(
        choices.len(),
        summary["decisions"].as_u64().unwrap() as usize
    );
    let acted: Vec<&serde_json::Value> = choices.iter().filter(|c| c.get("j").is_some()).collect();
    assert!(!acted.is_empty());
    for c in acted {
        for key in ["j", "s1", "s2", "log_posterior"] {
            assert!(c[key].is_number(), "{c}");
        }
        assert_eq!(c["mode"].as_array().unwrap().len(), 2);
    }
    // The robot's motion scored by likelihood, as the paper writes the
    // posterior: the summary says so, and the flag reaches the step (the
    // first decision's motion term is the typicality one less the
    // executed actions' entropies, so it differs).
    assert_eq!(summary["robot_motion"], "typicality");
    let paper_dir = dir.join("paper");
    ok(&run(&paper_dir, &["--robot-motion", "likelihood"]));
    let paper: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(paper_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(paper["robot_motion"], "likelihood");
    let first_motion = |dir: &Path| {
        let rec = std::fs::read_to_string(dir.join("recording.jsonl")).unwrap();
        rec.lines()
            .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
            .find_map(|v| v.get("choice").and_then(|c| c["terms"]["motion"].as_f64()))
            .unwrap()
    };
    assert_ne!(first_motion(&out_dir), first_motion(&paper_dir));
    // A decision rate above the control rate is refused, and nothing written.
    let bad = dir.join("bad");
    let out = run(&bad, &["--rate", "50"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("--rate"));
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn eval_on_the_shipped_sbu_clips_writes_the_documented_results() {
    // Actors s01-s03 train, the sets with s04 or s05 test (the shipped
    // clips: shaking hands and exchanging an object).
    let sbu = fixtures().join("sbu");
    let dirs = |names: &[&str]| -> Vec<String> {
        names
            .iter()
            .map(|n| sbu.join(n).display().to_string())
            .collect()
    };
    let train = dirs(&["s01s02", "s01s03", "s02s01", "s02s03", "s03s02"]);
    let test = dirs(&["s03s04", "s03s05", "s04s02", "s04s03", "s05s03"]);
    let out = tmp("eval");
    let mut args = vec![
        "eval",
        "--out",
        out.to_str().unwrap(),
        "--limit",
        "2",
        "--train",
    ];
    args.extend(train.iter().map(String::as_str));
    args.push("--test");
    args.extend(test.iter().map(String::as_str));
    let text = ok(&sag(&args));
    assert!(text.contains("| sag |"), "{text}");
    let names: Vec<String> = file_names(&out);
    assert_eq!(
        names,
        [
            "difference-hand-over.svg",
            "difference-shake-hands.svg",
            "results.csv",
            "results.json",
            "table.md",
            "table.svg"
        ]
    );
    for svg in ["table.svg", "difference-shake-hands.svg"] {
        let text = std::fs::read_to_string(out.join(svg)).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("sag") && text.contains("b1"),
            "{svg}"
        );
    }
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let cats = r["categories"].as_object().unwrap();
    assert_eq!(
        cats.keys().collect::<Vec<_>>(),
        ["hand-over", "shake-hands"]
    );
    for (c, v) in cats {
        let methods = v["methods"].as_object().unwrap();
        assert_eq!(
            methods.keys().collect::<Vec<_>>(),
            [
                "b1",
                "b2",
                "copy-human",
                "mean-trajectory",
                "promp",
                "replay",
                "sag",
                "static-mean"
            ],
            "{c}"
        );
        for (m, x) in methods {
            assert_eq!(x["recordings"], 2, "{c} {m}");
            assert_eq!(x["failed"], 0, "{c} {m}");
            assert_eq!(x["limit_interventions"], 0, "{c} {m}");
            let d = x["mean_joint_angle_difference"].as_f64().unwrap();
            assert!(d > 0.0 && d < 3.2, "{c} {m}: {d}");
            assert!(x.get("success_rate").is_some(), "{c} {m}");
        }
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 2 * 8);
    assert!(csv.starts_with("category,recording,method,mean_joint_angle_difference,success,"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn learn_a_recognizer_on_sbus_eight_classes_and_recognize_with_the_documented_json() {
    // Actors s01-s03 of both SBU folders train; two recordings of s04 test.
    let train: Vec<String> = ["sbu", "sbu-more"]
        .iter()
        .flat_map(|d| {
            ["s01s02", "s01s03", "s02s01", "s02s03", "s03s02"]
                .iter()
                .map(move |s| fixtures().join(d).join(s).display().to_string())
        })
        .collect();
    let out = tmp("recognizer");
    let mut args = vec![
        "learn",
        "--category",
        "all",
        "--recognizer",
        "--calibrate-none",
        "--weigh-tracks",
        "--out",
    ];
    let o = out.display().to_string();
    args.push(&o);
    args.push("--data");
    args.extend(train.iter().map(String::as_str));
    let text = ok(&sag(&args));
    assert!(text.contains("temperature"), "{text}");
    let names: Vec<String> = file_names(&out);
    assert_eq!(
        names,
        [
            "approaching.json",
            "departing.json",
            "descriptor.json",
            "hand-over.json",
            "hugging.json",
            "kicking.json",
            "none.json",
            "punching.json",
            "pushing.json",
            "recognizer.json",
            "shake-hands.json"
        ]
    );
    // The descriptor knows the eight interactions.
    let d: sag_infer::Descriptor =
        serde_json::from_str(&std::fs::read_to_string(out.join("descriptor.json")).unwrap())
            .unwrap();
    assert_eq!(d.classes.len(), 8);
    // Every grammar, the background's too, at the recogniser's one size:
    // the learner's own default would choose a size for each.
    for n in names
        .iter()
        .filter(|n| *n != "recognizer.json" && *n != "descriptor.json")
    {
        let g: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join(n)).unwrap()).unwrap();
        for a in 0..2 {
            assert_eq!(g["actions"][a].as_array().unwrap().len(), 5, "{n}");
        }
    }
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("recognizer.json")).unwrap())
            .unwrap();
    assert!(r["temperature"].as_f64().unwrap() > 1.0, "{r}");
    // The terms' spread is chosen from the cross-validation's grid.
    let spread = &r["min_spread"];
    assert!(
        spread.is_null() || sag_eval::recognition::SPREADS.contains(&spread.as_f64()),
        "{r}"
    );
    // --calibrate-none fits the background's bias (0 without it).
    let bias = r["none_bias"].as_f64().unwrap();
    assert!(bias.is_finite() && bias != 0.0, "{r}");
    // --weigh-tracks fits the tracks' weights (agent 1's fixed at 1).
    let w: Vec<f64> = r["track_weights"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(w.len(), 4);
    assert_eq!(w[0], 1.0);
    assert!(
        w[1..].iter().all(|x| *x > 0.0) && w[1..3] != [1.0, 1.0] && w[3] != 1.0,
        "{r}"
    );
    assert_eq!(r["fitted_on"], 69);
    assert_eq!(r["interactions"].as_array().unwrap().len(), 8);

    let a = fixtures().join("sbu/s04s02/05/001/skeleton_pos.txt");
    let b = fixtures().join("sbu-more/s04s02/01/001/skeleton_pos.txt");
    let text = ok(&sag(&[
        "recognize",
        "--grammars",
        &o,
        "--json",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
    ]));
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    for (v, truth) in lines.iter().zip(["shake-hands", "approaching"]) {
        assert_eq!(v["truth"], truth);
        let p = v["probabilities"].as_object().unwrap();
        assert_eq!(p.len(), 9, "eight interactions and none");
        let sum: f64 = p.values().map(|x| x.as_f64().unwrap()).sum();
        assert!((sum - 1.0).abs() < 1e-9);
        let best = p
            .iter()
            .max_by(|x, y| x.1.as_f64().unwrap().total_cmp(&y.1.as_f64().unwrap()))
            .unwrap()
            .0;
        assert_eq!(v["recognized"].as_str().unwrap(), best);
        let timeline = v["timeline"].as_array().unwrap();
        assert!(timeline.len() >= 10);
        let ts: Vec<f64> = timeline.iter().map(|m| m["t"].as_f64().unwrap()).collect();
        assert!(ts.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(
            timeline.last().unwrap()["probabilities"],
            v["probabilities"]
        );
    }
    // The spread in recognizer.json is what the recogniser scores with:
    // another spread, other probabilities; a file without the key reads
    // as the terms as learned.
    let file = out.join("recognizer.json");
    let fitted = std::fs::read_to_string(&file).unwrap();
    let probabilities = |text: &str| -> serde_json::Value {
        std::fs::write(&file, text).unwrap();
        let line = ok(&sag(&[
            "recognize",
            "--grammars",
            &o,
            "--json",
            a.to_str().unwrap(),
        ]));
        serde_json::from_str::<serde_json::Value>(line.trim()).unwrap()["probabilities"].clone()
    };
    let mut v: serde_json::Value = serde_json::from_str(&fitted).unwrap();
    v["min_spread"] = serde_json::Value::Null;
    let as_learned = probabilities(&v.to_string());
    v["min_spread"] = serde_json::json!(1.0);
    assert_ne!(probabilities(&v.to_string()), as_learned);
    v.as_object_mut().unwrap().remove("min_spread");
    assert_eq!(probabilities(&v.to_string()), as_learned);
    // The descriptor counts as its weight says: weighed 0 it is as if
    // there were none; a file of three weights (written before the
    // descriptor) gives it 1; two weights are refused.
    let descriptor = out.join("descriptor.json");
    let kept = std::fs::read_to_string(&descriptor).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&fitted).unwrap();
    let with = probabilities(&v.to_string());
    v["track_weights"][3] = serde_json::json!(0.0);
    let weighed_out = probabilities(&v.to_string());
    assert_ne!(weighed_out, with);
    std::fs::remove_file(&descriptor).unwrap();
    v["track_weights"][3] = serde_json::json!(1.0);
    assert_eq!(probabilities(&v.to_string()), weighed_out);
    std::fs::write(&descriptor, &kept).unwrap();
    v["track_weights"].as_array_mut().unwrap().pop();
    assert_ne!(probabilities(&v.to_string()), weighed_out);
    v["track_weights"].as_array_mut().unwrap().pop();
    std::fs::write(&file, v.to_string()).unwrap();
    let refused = sag(&["recognize", "--grammars", &o, a.to_str().unwrap()]);
    assert!(!refused.status.success());
    assert!(
        String::from_utf8_lossy(&refused.stderr).contains("track_weights has 2 entries"),
        "{}",
        String::from_utf8_lossy(&refused.stderr)
    );
    std::fs::write(&file, fitted).unwrap();
    // The text form names every file; a folder is searched.
    let text = ok(&sag(&[
        "recognize",
        "--grammars",
        &o,
        fixtures().join("sbu/s04s02").to_str().unwrap(),
    ]));
    assert_eq!(text.lines().count(), 3, "{text}");
    assert!(text.contains("over time: 10 %"), "{text}");
    // The robot choosing the interaction itself, in the simulator.
    let run = tmp("run-grammars");
    let text = ok(&sag(&[
        "run",
        "--grammars",
        &o,
        "--human",
        a.to_str().unwrap(),
        "--threshold",
        "0.2",
        "--out",
        run.to_str().unwrap(),
    ]));
    assert!(text.contains("labelled shake-hands"), "{text}");
    assert_eq!(file_names(&run), ["recording.jsonl", "summary.json"]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    for key in [
        "source",
        "truth",
        "threshold",
        "first_acting_at",
        "final_acting",
        "changes",
        "decisions",
        "max_joint_step",
        "steps",
    ] {
        assert!(s.get(key).is_some(), "{key}: {s}");
    }
    assert_eq!(s["truth"], "shake-hands");
    let lines = std::fs::read_to_string(run.join("recording.jsonl")).unwrap();
    assert_eq!(lines.lines().count() as u64, s["steps"].as_u64().unwrap());
    for bad in [
        vec!["--threshold", "0"],
        vec!["--backend", "ros"],
        vec!["--grammar", "x.json"],
    ] {
        let mut args = vec!["run", "--grammars", &o, "--human", a.to_str().unwrap()];
        args.extend(bad.iter().copied());
        args.extend(["--out", run.to_str().unwrap()]);
        assert!(!sag(&args).status.success(), "{bad:?} accepted");
    }
    let _ = std::fs::remove_dir_all(&run);
    // Refused: a folder without grammars, a recogniser of one interaction.
    let empty = tmp("no-grammars");
    std::fs::create_dir_all(&empty).unwrap();
    let e = sag(&[
        "recognize",
        "--grammars",
        empty.to_str().unwrap(),
        a.to_str().unwrap(),
    ]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("no grammars"));
    let e = sag(&[
        "learn",
        "--category",
        "shake-hands",
        "--recognizer",
        "--data",
        &train[0],
        "--out",
        out.join("x.json").to_str().unwrap(),
    ]);
    assert!(!e.status.success());
    assert!(String::from_utf8_lossy(&e.stderr).contains("several categories"));
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn eval_recognize_on_sbus_eight_classes_writes_the_documented_files() {
    // Actors s01-s03 train, the sets with s04 or s05 test, both folders;
    // two test recordings per class.
    let sets = |names: &[&str]| -> Vec<String> {
        ["sbu", "sbu-more"]
            .iter()
            .flat_map(|d| names.iter().map(move |s| fixtures().join(d).join(s)))
            .filter(|p| p.exists())
            .map(|p| p.display().to_string())
            .collect()
    };
    let train = sets(&["s01s02", "s01s03", "s02s01", "s02s03", "s03s02"]);
    let test = sets(&["s03s04", "s03s05", "s04s02", "s04s03", "s05s02", "s05s03"]);
    let out = tmp("eval-recognize");
    let o = out.display().to_string();
    let mut args = vec![
        "eval",
        "--recognize",
        "--limit",
        "2",
        "--out",
        &o,
        "--train",
    ];
    args.extend(train.iter().map(String::as_str));
    args.push("--test");
    args.extend(test.iter().map(String::as_str));
    let text = ok(&sag(&args));
    assert!(text.contains("| accuracy |"), "{text}");
    assert!(text.contains("Confusion at 100 %"), "{text}");
    let names: Vec<String> = file_names(&out);
    assert_eq!(
        names,
        ["recognition.json", "recognition.md", "recognition.svg"]
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("recognition.json")).unwrap())
            .unwrap();
    assert_eq!(r["fractions"].as_array().unwrap().len(), 5);
    assert_eq!(r["accuracy"].as_array().unwrap().len(), 5);
    assert_eq!(r["options"].as_array().unwrap().len(), 9);
    assert_eq!(r["files"].as_array().unwrap().len(), 16, "two per class");
    assert!((r["chance"].as_f64().unwrap() - 0.125).abs() < 1e-12);
    let confusion = &r["confusion"][4];
    let total: u64 = confusion
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|row| row.as_array().unwrap().iter().map(|c| c.as_u64().unwrap()))
        .sum();
    assert_eq!(total, 16);
    for key in [
        "reliability",
        "expected_calibration_error",
        "log_loss",
        "temperature",
    ] {
        assert!(!r[key].is_null(), "{key}");
    }
    // Without --calibrate-none the background has no bias; "none" with each
    // recording's own grammar left out is measured all the same.
    assert_eq!(r["none_bias"].as_f64(), Some(0.0));
    // The grammars' tracks weigh 1 without --weigh-tracks; the
    // descriptor's weight is fitted.
    let w = r["track_weights"].as_array().unwrap();
    assert_eq!(w[..3], [1.0, 1.0, 1.0]);
    assert!(w[3].as_f64().unwrap() != 1.0, "{r}");
    let spread = &r["min_spread"];
    assert!(
        spread.is_null() || sag_eval::recognition::SPREADS.contains(&spread.as_f64()),
        "{r}"
    );
    for key in ["none_when_unknown", "none_log_loss"] {
        assert_eq!(r[key].as_array().unwrap().len(), 5, "{key}");
    }
    let svg = std::fs::read_to_string(out.join("recognition.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("chance"));
    let _ = std::fs::remove_dir_all(&out);
}
