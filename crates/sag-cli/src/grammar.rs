//! `sag learn` and `sag show`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use sag_aog::Grammar;
use sag_learn::{LearnConfig, Observer, Progress, StageName};
use sag_skeleton::{Sequence, read_any};

/// Shows sweeps, labels changed and the log posterior as learning goes
/// (with the category's name when several are learned at once).
struct Bar {
    bar: ProgressBar,
    names: Vec<String>,
}

impl Observer for Bar {
    fn sweep(&self, p: &Progress) {
        let stage = match p.stage {
            StageName::Actions(i) => format!("atomic actions of agent {i}"),
            StageName::Subtasks => "joint sub-tasks".to_owned(),
        };
        let who = self
            .names
            .get(p.job)
            .map(|n| format!("{n}: "))
            .unwrap_or_default();
        self.bar.set_message(format!(
            "{who}{stage}, restart {}: sweep {} at T {:.2}, {} labels changed, log posterior {:.1}",
            p.restart + 1,
            p.sweep + 1,
            p.temperature,
            p.changed,
            p.log_posterior
        ));
        self.bar.tick();
    }
}

/// `sag learn`: one category into the file `out`, or several (repeated
/// `--category`, or `all`) in parallel into the folder `out`, one
/// `CATEGORY.json` each.
pub(crate) fn learn(
    categories: &[String],
    data_dirs: &[PathBuf],
    out: &Path,
    cfg: &LearnConfig,
    report: bool,
    recognizer: Option<sag_eval::recognition::Calibrate>,
) -> Result<(), String> {
    let mut files = Vec::new();
    for d in data_dirs {
        files.extend(crate::inspect::find(d)?);
    }
    let data = Dirs(data_dirs);
    let mut by_category: BTreeMap<String, Vec<Sequence>> = BTreeMap::new();
    for f in &files {
        let s = read_any(f).map_err(|e| e.to_string())?;
        by_category
            .entry(s.meta.category.clone())
            .or_default()
            .push(s);
    }
    let found = || -> String {
        let found: Vec<String> = by_category
            .iter()
            .map(|(c, v)| format!("{c} ({})", v.len()))
            .collect();
        if found.is_empty() {
            "none".to_owned()
        } else {
            found.join(", ")
        }
    };
    let all = categories.iter().any(|c| c == "all");
    let wanted: Vec<String> = if all {
        by_category.keys().cloned().collect()
    } else {
        let mut w: Vec<String> = Vec::new();
        for c in categories {
            if !w.contains(c) {
                w.push(c.clone());
            }
        }
        w
    };
    if wanted.is_empty() {
        return Err(format!("{}: no recordings; found: none", data));
    }
    let mut jobs: Vec<(&str, &[Sequence])> = Vec::with_capacity(wanted.len());
    for c in &wanted {
        let Some(seqs) = by_category.get(c) else {
            return Err(format!(
                "{}: no recordings of category {c:?}; found: {}",
                data,
                found()
            ));
        };
        jobs.push((c.as_str(), seqs.as_slice()));
    }
    let single = wanted.len() == 1 && !all;
    if recognizer.is_some() && single {
        return Err(
            "--recognizer needs several categories (repeat --category, or give all)".into(),
        );
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let observer = Bar {
        bar: bar.clone(),
        names: if single { Vec::new() } else { wanted.clone() },
    };
    let start = Instant::now();
    let results = sag_learn::learn_many(&jobs, cfg, &observer);
    let elapsed = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    if !single {
        std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    }
    let mut failed = Vec::new();
    for ((category, seqs), result) in jobs.iter().zip(results) {
        let learned = match result {
            Ok(l) => l,
            Err(e) => {
                eprintln!("sag: {category}: {e}");
                failed.push(category.to_string());
                continue;
            }
        };
        for (name, why) in &learned.skipped {
            eprintln!("sag: skipped {name}: {why}");
        }
        let path = if single {
            out.to_path_buf()
        } else {
            out.join(format!("{}.json", file_stem(category)))
        };
        learned
            .grammar
            .write_file(&path)
            .map_err(|e| e.to_string())?;
        let timing = if single {
            format!(" in {elapsed:.2} s")
        } else {
            String::new()
        };
        say!(
            "learned {category} from {} sequences{timing} (sweeps {:?}, log posterior {:.1}); grammar written to {}",
            seqs.len() - learned.skipped.len(),
            learned.sweeps,
            learned.log_posterior,
            path.display()
        );
        if let Some(c) = &learned.sizes {
            let bic = |a: usize| -> String {
                c.sizes
                    .iter()
                    .zip(&c.bic[a])
                    .map(|(k, b)| format!("{k}: {b:.0}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            say!(
                "{category}: {} atomic actions for agent 1 (BIC {}), {} for agent 2 (BIC {})",
                c.chosen[0],
                bic(0),
                c.chosen[1],
                bic(1)
            );
        }
        if report {
            print_report(category, &learned);
        }
    }
    if !single {
        say!(
            "learned {} of {} categories in {elapsed:.2} s",
            jobs.len() - failed.len(),
            jobs.len()
        );
    }
    if !failed.is_empty() {
        return Err(format!("learning failed for {}", failed.join(", ")));
    }
    if let Some(calibrate) = recognizer {
        let train: BTreeMap<String, Vec<Sequence>> = jobs
            .iter()
            .map(|(c, s)| ((*c).to_owned(), s.to_vec()))
            .collect();
        crate::recognize::learn_recognizer(&train, cfg, calibrate, out)?;
    }
    Ok(())
}

/// Folders, shown in messages as `a, b`.
struct Dirs<'a>(&'a [PathBuf]);

impl std::fmt::Display for Dirs<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<String> = self.0.iter().map(|d| d.display().to_string()).collect();
        f.write_str(&names.join(", "))
    }
}

/// How stable the result is: the joint stage's restarts, and how many of
/// them bundle each relation attribute.
fn print_report(category: &str, learned: &sag_learn::Learned) {
    let lps = &learned.restart_log_posteriors;
    let best = lps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let worst = lps.iter().copied().fold(f64::INFINITY, f64::min);
    say!(
        "{category}: {} restarts of the joint sub-task stage, its log posterior {best:.1} (best, kept) to {worst:.1}",
        lps.len()
    );
    if learned.agreement.is_empty() {
        say!("  no restart bundles a relation attribute");
    }
    for a in &learned.agreement {
        say!(
            "  {}: {} of {} restarts{}",
            a.attribute,
            a.restarts,
            a.of,
            if a.in_grammar {
                " (in the grammar)"
            } else {
                ""
            }
        );
    }
}

/// A category name as a file name: anything but letters, digits, `-`, `_`
/// and `.` becomes `_`.
fn file_stem(category: &str) -> String {
    let s: String = category
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.chars().all(|c| c == '.') {
        "category".to_owned()
    } else {
        s
    }
}

pub(crate) fn show(
    path: &Path,
    dot: Option<&Path>,
    svg: Option<&Path>,
    png: Option<&Path>,
) -> Result<(), String> {
    let g = Grammar::read_file(path).map_err(|e| e.to_string())?;
    say!(
        "grammar of {} ({}), learned from {} sequences, seed {}",
        g.category,
        path.display(),
        g.provenance.sequences,
        g.provenance.seed
    );
    say!("  {}", g.provenance.notes);
    say!(
        "  log posterior of the training parses: {:.1}",
        g.provenance.log_posterior
    );
    say!("joint sub-tasks:");
    for (j, m) in g.subtasks.iter().enumerate() {
        let rel: Vec<String> = m
            .relations
            .iter()
            .map(|r| {
                format!(
                    "{} ({:.2} m, change {:.2} m)",
                    r.describe(),
                    r.mean_distance,
                    r.mean_change
                )
            })
            .collect();
        let mut next: Vec<(usize, f64)> = g.subtask_transitions[j]
            .iter()
            .copied()
            .enumerate()
            .collect();
        next.sort_by(|a, b| b.1.total_cmp(&a.1));
        let next: Vec<String> = next
            .iter()
            .take(2)
            .map(|(k, p)| format!("J{k} {p:.2}"))
            .collect();
        say!(
            "  J{j}: {} intervals, median {:.0} frames; {}; followed by {}",
            m.count,
            m.duration.median(),
            if rel.is_empty() {
                "no relation attribute".to_owned()
            } else {
                rel.join("; ")
            },
            next.join(", ")
        );
        for i in 0..2 {
            let c: Vec<String> = g.edges.concurrency[i]
                .iter()
                .filter(|e| e.from == j)
                .map(|e| format!("S{}_{} {:.2}", i + 1, e.to, e.p))
                .collect();
            say!("       agent {} does {}", i + 1, c.join(", "));
        }
    }
    for i in 0..2 {
        say!("atomic actions of agent {}:", i + 1);
        for (a, m) in g.actions[i].iter().enumerate() {
            let mut next: Vec<(usize, f64)> = g.action_transitions[i][a]
                .iter()
                .copied()
                .enumerate()
                .collect();
            next.sort_by(|x, y| y.1.total_cmp(&x.1));
            say!(
                "  S{}_{a}: {} intervals, median {:.0} frames; left arm {}, right arm {} (mean hand movement {:.2} / {:.2} m); followed by S{}_{} {:.2}",
                i + 1,
                m.count,
                m.duration.median(),
                m.motion[0].word(),
                m.motion[1].word(),
                m.limbs[0].hand_move.mean_length(),
                m.limbs[1].hand_move.mean_length(),
                i + 1,
                next[0].0,
                next[0].1
            );
        }
    }
    let text = g.to_dot();
    if let Some(p) = dot {
        std::fs::write(p, &text).map_err(|e| format!("{}: {e}", p.display()))?;
        say!("DOT written to {}", p.display());
    }
    for p in [svg, png].into_iter().flatten() {
        sag_aog::dot::render(&text, p).map_err(|e| e.to_string())?;
        say!("drawing written to {}", p.display());
    }
    Ok(())
}
