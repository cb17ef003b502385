//! `sag learn` and `sag show`.

use std::path::Path;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use sag_aog::Grammar;
use sag_learn::{LearnConfig, Observer, Progress, StageName};
use sag_skeleton::read_any;

/// Shows sweeps, labels changed and the log posterior as learning goes.
struct Bar(ProgressBar);

impl Observer for Bar {
    fn sweep(&self, p: &Progress) {
        let stage = match p.stage {
            StageName::Actions(i) => format!("atomic actions of agent {i}"),
            StageName::Subtasks => "joint sub-tasks".to_owned(),
        };
        self.0.set_message(format!(
            "{stage}, restart {}: sweep {} at T {:.2}, {} labels changed, log posterior {:.1}",
            p.restart + 1,
            p.sweep + 1,
            p.temperature,
            p.changed,
            p.log_posterior
        ));
        self.0.tick();
    }
}

pub(crate) fn learn(
    category: &str,
    data: &Path,
    out: &Path,
    cfg: &LearnConfig,
) -> Result<(), String> {
    let files = crate::inspect::find(data)?;
    let mut seqs = Vec::new();
    let mut seen = std::collections::BTreeMap::new();
    for f in &files {
        let s = read_any(f).map_err(|e| e.to_string())?;
        *seen.entry(s.meta.category.clone()).or_insert(0) += 1;
        if s.meta.category == category {
            seqs.push(s);
        }
    }
    if seqs.is_empty() {
        let found: Vec<String> = seen.iter().map(|(c, n)| format!("{c} ({n})")).collect();
        return Err(format!(
            "{}: no recordings of category {category:?}; found: {}",
            data.display(),
            if found.is_empty() {
                "none".to_owned()
            } else {
                found.join(", ")
            }
        ));
    }
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    let start = Instant::now();
    let learned =
        sag_learn::learn(category, &seqs, cfg, &Bar(bar.clone())).map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    for (name, why) in &learned.skipped {
        eprintln!("sag: skipped {name}: {why}");
    }
    learned.grammar.write_file(out).map_err(|e| e.to_string())?;
    println!(
        "learned {category} from {} sequences in {:.2} s (sweeps {:?}, log posterior {:.1}); grammar written to {}",
        seqs.len() - learned.skipped.len(),
        start.elapsed().as_secs_f64(),
        learned.sweeps,
        learned.log_posterior,
        out.display()
    );
    Ok(())
}

pub(crate) fn show(
    path: &Path,
    dot: Option<&Path>,
    svg: Option<&Path>,
    png: Option<&Path>,
) -> Result<(), String> {
    let g = Grammar::read_file(path).map_err(|e| e.to_string())?;
    println!(
        "grammar of {} ({}), learned from {} sequences, seed {}",
        g.category,
        path.display(),
        g.provenance.sequences,
        g.provenance.seed
    );
    println!("  {}", g.provenance.notes);
    println!(
        "  log posterior of the training parses: {:.1}",
        g.provenance.log_posterior
    );
    println!("joint sub-tasks:");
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
        println!(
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
            println!("       agent {} does {}", i + 1, c.join(", "));
        }
    }
    for i in 0..2 {
        println!("atomic actions of agent {}:", i + 1);
        for (a, m) in g.actions[i].iter().enumerate() {
            let mut next: Vec<(usize, f64)> = g.action_transitions[i][a]
                .iter()
                .copied()
                .enumerate()
                .collect();
            next.sort_by(|x, y| y.1.total_cmp(&x.1));
            println!(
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
        println!("DOT written to {}", p.display());
    }
    for p in [svg, png].into_iter().flatten() {
        sag_aog::dot::render(&text, p)?;
        println!("drawing written to {}", p.display());
    }
    Ok(())
}
