//! `sag eval`: the paper's Experiment 1 (Table II) for every method of
//! `sag-eval`, on the synthetic corpus (Sec. VIII's split) or on any two
//! folders of recordings.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressStyle};
use sag_eval::{Split, default_methods, evaluate, report, summarise};
use sag_skeleton::{Sequence, read_any};
use sag_synth::Category;

/// What to evaluate on.
pub(crate) enum Data {
    /// The synthetic corpus at the seed, these categories.
    Synthetic(Vec<Category>),
    /// Two folders of recordings, grouped by the recordings' category.
    Folders {
        train: Vec<PathBuf>,
        test: Vec<PathBuf>,
        categories: Vec<String>,
    },
}

fn read_dirs(dirs: &[PathBuf]) -> Result<Vec<Sequence>, String> {
    let mut out = Vec::new();
    for dir in dirs {
        let files = crate::inspect::find(dir)?;
        if files.is_empty() {
            return Err(format!("{}: no recordings", dir.display()));
        }
        for f in &files {
            out.push(read_any(f).map_err(|e| e.to_string())?);
        }
    }
    Ok(out)
}

fn by_category(seqs: Vec<Sequence>) -> BTreeMap<String, Vec<Sequence>> {
    let mut out: BTreeMap<String, Vec<Sequence>> = BTreeMap::new();
    for s in seqs {
        out.entry(s.meta.category.clone()).or_default().push(s);
    }
    out
}

fn spread(mut v: Vec<Sequence>, limit: Option<usize>) -> Vec<Sequence> {
    match limit {
        Some(n) if n < v.len() => {
            let len = v.len();
            let keep: Vec<usize> = (0..n).map(|k| k * len / n).collect();
            let mut i = 0;
            v.retain(|_| {
                let k = keep.contains(&i);
                i += 1;
                k
            });
            v
        }
        _ => v,
    }
}

/// `sag eval --recognize`: grammars of every interaction (and the
/// background) learned from the training recordings, the recogniser's
/// temperature fitted on them by cross-validation, and its answers on the
/// test recordings at 10-100 % of each: `recognition.json`,
/// `recognition.md`, `recognition.svg`.
pub(crate) fn recognize(
    data: Data,
    limit: Option<usize>,
    seed: u64,
    calibrate: sag_eval::recognition::Calibrate,
    out: &Path,
) -> Result<(), String> {
    use sag_eval::recognition;
    if limit == Some(0) {
        return Err("--limit must be at least 1".into());
    }
    let (train, test): (BTreeMap<String, Vec<Sequence>>, Vec<Sequence>) = match data {
        Data::Synthetic(cats) => {
            let mut train = BTreeMap::new();
            let mut test = Vec::new();
            for c in cats {
                let s = sag_eval::synthetic_split(c, seed, limit).map_err(|e| e.to_string())?;
                s.check().map_err(|e| e.to_string())?;
                train.insert(s.category, s.train);
                test.extend(s.test);
            }
            (train, test)
        }
        Data::Folders {
            train,
            test,
            categories,
        } => {
            let keep = |c: &String| categories.is_empty() || categories.contains(c);
            let train: BTreeMap<String, Vec<Sequence>> = by_category(read_dirs(&train)?)
                .into_iter()
                .filter(|(c, _)| keep(c))
                .collect();
            let mut kept = Vec::new();
            for (c, seqs) in by_category(read_dirs(&test)?) {
                if !keep(&c) {
                    continue;
                }
                if !train.contains_key(&c) {
                    say!("{c}: no training recordings; its test recordings are skipped");
                    continue;
                }
                kept.extend(spread(seqs, limit));
            }
            (train, kept)
        }
    };
    if train.len() < 2 {
        return Err("recognition needs at least two interactions with training recordings".into());
    }
    if test.is_empty() {
        return Err("no test recordings".into());
    }
    let names: std::collections::BTreeSet<&str> = train
        .values()
        .flatten()
        .map(|s| s.meta.name.as_str())
        .collect();
    if let Some(s) = test.iter().find(|s| names.contains(s.meta.name.as_str())) {
        return Err(format!(
            "{} is both a training and a test recording",
            s.meta.name
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut learn = sag_learn::LearnConfig::default();
    learn.seed = seed;
    say!(
        "learning {} grammars and the background from {} recordings",
        train.len(),
        train.values().map(Vec::len).sum::<usize>()
    );
    let (grammars, background) =
        recognition::learn_grammars(&train, &learn).map_err(|e| e.to_string())?;
    let mut cfg = sag_infer::InteractionConfig::default();
    let describe = !calibrate.no_descriptor;
    let descriptor = if describe {
        Some(recognition::learn_descriptor(&train, &learn, &cfg).map_err(|e| e.to_string())?)
    } else {
        None
    };
    let fitted = recognition::fit_cross_validated(&train, &learn, &cfg, describe, calibrate)
        .map_err(|e| e.to_string())?;
    fitted.apply(&mut cfg);
    let test: Vec<Sequence> = test
        .iter()
        .map(|s| recognition::prepared(s, &learn))
        .collect::<Result<_, _>>()
        .map_err(|e| e.to_string())?;
    let r =
        recognition::evaluate_recognition(&grammars, &background, descriptor.as_ref(), &test, &cfg)
            .map_err(|e| e.to_string())?;
    recognition::write(&r, out).map_err(|e| e.to_string())?;
    for line in recognition::markdown(&r).lines() {
        say!("{line}");
    }
    say!(
        "\nwrote {0}/recognition.json, {0}/recognition.md, {0}/recognition.svg",
        out.display()
    );
    Ok(())
}

pub(crate) fn eval(
    data: Data,
    limit: Option<usize>,
    seed: u64,
    out: &Path,
    keep_runs: bool,
) -> Result<(), String> {
    if limit == Some(0) {
        return Err("--limit must be at least 1".into());
    }
    let splits: Vec<Split> = match data {
        Data::Synthetic(cats) => cats
            .into_iter()
            .map(|c| sag_eval::synthetic_split(c, seed, limit).map_err(|e| e.to_string()))
            .collect::<Result<_, _>>()?,
        Data::Folders {
            train,
            test,
            categories,
        } => {
            let mut tr = by_category(read_dirs(&train)?);
            let te = by_category(read_dirs(&test)?);
            let mut v = Vec::new();
            for (c, seqs) in te {
                if !categories.is_empty() && !categories.contains(&c) {
                    continue;
                }
                let Some(t) = tr.remove(&c) else {
                    say!("{c}: no training recordings; skipped");
                    continue;
                };
                v.push(Split {
                    category: c,
                    train: t,
                    test: spread(seqs, limit),
                });
            }
            if v.is_empty() {
                return Err("no category has both training and test recordings".into());
            }
            v
        }
    };
    for s in &splits {
        s.check().map_err(|e| e.to_string())?;
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let runs = if keep_runs {
        out.join("runs")
    } else {
        std::env::temp_dir().join(format!("sag-eval-{}", std::process::id()))
    };
    let names: Vec<String> = default_methods()
        .iter()
        .map(|m| m.name().to_owned())
        .collect();
    let total: usize = splits.iter().map(|s| s.test.len() * names.len()).sum();
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template("[{elapsed}] {bar:30} {pos}/{len} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut scores = Vec::new();
    for split in &splits {
        bar.set_message(format!("{}: training", split.category));
        let mut methods = default_methods();
        let progress = |s: &sag_eval::Score| {
            bar.inc(1);
            bar.set_message(format!("{} {} {}", s.category, s.recording, s.method));
        };
        let r = evaluate(
            split,
            &mut methods,
            seed,
            &runs.join(&split.category),
            &progress,
        );
        match r {
            Ok(v) => scores.extend(v),
            Err(e) => {
                bar.abandon();
                if !keep_runs {
                    let _ = std::fs::remove_dir_all(&runs);
                }
                return Err(e.to_string());
            }
        }
    }
    bar.finish_and_clear();
    if !keep_runs {
        let _ = std::fs::remove_dir_all(&runs);
    }
    let results = summarise(&scores, seed);
    report::write(&results, &names, out).map_err(|e| e.to_string())?;
    for line in report::markdown(&results, &names).lines() {
        say!("{line}");
    }
    say!(
        "\nwrote {0}/results.json, {0}/results.csv, {0}/table.md, {0}/table.svg, {0}/difference-CATEGORY.svg{1}",
        out.display(),
        if keep_runs {
            format!(" and every run under {}", runs.display())
        } else {
            String::new()
        }
    );
    Ok(())
}
