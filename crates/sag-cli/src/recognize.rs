//! `sag recognize`: which interaction each recording's agent 1 is starting,
//! over the grammars of a folder (`sag learn --category all --recognizer`
//! writes one), and the recogniser's files.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use sag_aog::Grammar;
use sag_eval::recognition::{
    Calibrate, FRACTIONS, at_fraction, background_sample, fit_cross_validated, learn_descriptor,
    prepared, spread_words, timeline,
};
use sag_infer::{Descriptor, InteractionConfig, InteractionRecognizer, NONE, TRACKS};
use sag_learn::{LearnConfig, Silent};
use sag_skeleton::{Sequence, read_any};
use serde::{Deserialize, Serialize};

/// `recognizer.json` in a grammars folder: how the recogniser is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct RecognizerFile {
    /// The temperature the evidence is divided by.
    pub temperature: f64,
    /// The prior weight of "none of these" against 1 per interaction.
    pub none_weight: f64,
    /// Added to the background's tempered evidence, nats (0 in files
    /// written before it was fitted).
    #[serde(default)]
    pub none_bias: f64,
    /// The weights of agent 1's actions', agent 2's actions', the pair's
    /// sub-tasks' and the descriptor's evidence (`[1, 1, 1, 1]` in files
    /// written before they were fitted; three in files written before the
    /// descriptor, its weight then 1).
    #[serde(default = "unit_weights")]
    pub track_weights: Vec<f64>,
    /// The grammars' terms' narrowest spread when they score a person
    /// (`null`: as learned, and in files written before it was fitted).
    #[serde(default)]
    pub min_spread: Option<f64>,
    /// The interactions it was fitted for.
    pub interactions: Vec<String>,
    /// Training recordings the temperature and the bias were fitted on
    /// (two-fold cross-validation).
    pub fitted_on: usize,
}

const RECOGNIZER_FILE: &str = "recognizer.json";

/// The descriptor beside the grammars (`sag learn --recognizer` writes it
/// unless `--no-descriptor`).
const DESCRIPTOR_FILE: &str = "descriptor.json";

fn unit_weights() -> Vec<f64> {
    vec![1.0; TRACKS]
}

impl RecognizerFile {
    /// The four tracks' weights (a file of three gives the descriptor 1).
    fn weights(&self) -> Result<[f64; TRACKS], String> {
        let mut w = [1.0; TRACKS];
        match self.track_weights.len() {
            3 | TRACKS => {
                w[..self.track_weights.len()].copy_from_slice(&self.track_weights);
                Ok(w)
            }
            n => Err(format!(
                "{RECOGNIZER_FILE}: track_weights has {n} entries, not 3 or {TRACKS}"
            )),
        }
    }
}

/// `sag learn --recognizer`: the background grammar (`none.json`) and the
/// temperature and background bias (`recognizer.json`) beside the interactions' grammars in
/// `out`.
pub(crate) fn learn_recognizer(
    train: &BTreeMap<String, Vec<Sequence>>,
    cfg: &LearnConfig,
    calibrate: Calibrate,
    out: &Path,
) -> Result<(), String> {
    let sample = background_sample(train);
    let learned = sag_learn::learn(NONE, &sample, cfg, &Silent).map_err(|e| e.to_string())?;
    let path = out.join(format!("{NONE}.json"));
    learned
        .grammar
        .write_file(&path)
        .map_err(|e| e.to_string())?;
    say!(
        "learned the background (none of these) from {} recordings of every interaction; grammar written to {}",
        sample.len(),
        path.display()
    );
    let icfg = InteractionConfig::default();
    let describe = !calibrate.no_descriptor;
    let descriptor_path = out.join(DESCRIPTOR_FILE);
    if describe {
        let d = learn_descriptor(train, cfg, &icfg).map_err(|e| e.to_string())?;
        sag_run::write_json(&descriptor_path, &d).map_err(|e| e.to_string())?;
        say!(
            "learned the descriptor of {} interactions from {} recordings; written to {}",
            d.classes.len(),
            train.values().map(Vec::len).sum::<usize>(),
            descriptor_path.display()
        );
    } else if descriptor_path.exists() {
        // An older descriptor would be used with weights fitted without it.
        std::fs::remove_file(&descriptor_path)
            .map_err(|e| format!("{}: {e}", descriptor_path.display()))?;
    }
    let fitted =
        fit_cross_validated(train, cfg, &icfg, describe, calibrate).map_err(|e| e.to_string())?;
    let file = RecognizerFile {
        temperature: fitted.temperature,
        none_weight: icfg.none_weight,
        none_bias: fitted.none_bias,
        track_weights: fitted.track_weights.to_vec(),
        min_spread: fitted.min_spread,
        interactions: train.keys().cloned().collect(),
        fitted_on: train.values().map(Vec::len).sum(),
    };
    let path = out.join(RECOGNIZER_FILE);
    sag_run::write_json(&path, &file).map_err(|e| e.to_string())?;
    say!(
        "fitted the recogniser's terms' spread ({}), track weights ({:.2} / {:.2} / {:.2} / {:.2}), temperature ({:.1}) and background bias ({:.1} nats) by two-fold cross-validation; written to {}",
        spread_words(fitted.min_spread),
        fitted.track_weights[0],
        fitted.track_weights[1],
        fitted.track_weights[2],
        fitted.track_weights[3],
        fitted.temperature,
        fitted.none_bias,
        path.display()
    );
    Ok(())
}

/// The recogniser of a grammars folder: every `*.json` grammar in it (the
/// one of category `none` is the background), set by its
/// `recognizer.json` when there is one.
pub(crate) fn load(dir: &Path) -> Result<(InteractionRecognizer, Option<RecognizerFile>), String> {
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n != RECOGNIZER_FILE && n != DESCRIPTOR_FILE)
        })
        .collect();
    paths.sort();
    let mut grammars = Vec::new();
    let mut background = None;
    for p in &paths {
        let g = Grammar::read_file(p).map_err(|e| e.to_string())?;
        if g.category == NONE {
            background = Some(g);
        } else {
            grammars.push(g);
        }
    }
    if grammars.is_empty() {
        return Err(format!(
            "{}: no grammars (sag learn writes them)",
            dir.display()
        ));
    }
    let file = match std::fs::read_to_string(dir.join(RECOGNIZER_FILE)) {
        Ok(text) => Some(
            serde_json::from_str::<RecognizerFile>(&text)
                .map_err(|e| format!("{}: {e}", dir.join(RECOGNIZER_FILE).display()))?,
        ),
        Err(_) => None,
    };
    let mut cfg = InteractionConfig::default();
    if let Some(f) = &file {
        cfg.temperature = f.temperature;
        cfg.none_weight = f.none_weight;
        cfg.none_bias = f.none_bias;
        cfg.track_weights = f.weights()?;
        cfg.min_spread = f.min_spread;
    }
    let mut rec =
        InteractionRecognizer::new(grammars, background, &cfg).map_err(|e| e.to_string())?;
    let descriptor_path = dir.join(DESCRIPTOR_FILE);
    if let Ok(text) = std::fs::read_to_string(&descriptor_path) {
        let d: Descriptor = serde_json::from_str(&text)
            .map_err(|e| format!("{}: {e}", descriptor_path.display()))?;
        rec = rec
            .with_descriptor(d)
            .map_err(|e| format!("{}: {e}", descriptor_path.display()))?;
    }
    Ok((rec, file))
}

/// One recording's answer, as `--json` prints it.
#[derive(Debug, Clone, Serialize)]
struct Answer {
    file: String,
    /// The recording's own interaction label, if it has one.
    truth: Option<String>,
    recognized: String,
    probabilities: BTreeMap<String, f64>,
    timeline: Vec<Moment>,
}

#[derive(Debug, Clone, Serialize)]
struct Moment {
    t: f64,
    probabilities: BTreeMap<String, f64>,
}

/// `sag recognize`.
pub(crate) fn recognize(grammars: &Path, inputs: &[PathBuf], json: bool) -> Result<(), String> {
    let (mut rec, file) = load(grammars)?;
    if file.is_none() && !json {
        eprintln!(
            "sag: {} has no {RECOGNIZER_FILE}: the probabilities are the grammars' own, untempered (sag learn --recognizer fits the temperature and the background's bias)",
            grammars.display()
        );
    }
    let names = rec.names().to_vec();
    let mut files = Vec::new();
    for p in inputs {
        if p.is_dir() {
            files.extend(crate::inspect::find(p)?);
        } else {
            files.push(p.clone());
        }
    }
    if files.is_empty() {
        return Err("no recordings given".into());
    }
    let clean_cfg = LearnConfig::default();
    let mut stdout = std::io::stdout().lock();
    for f in &files {
        let seq = read_any(f).map_err(|e| e.to_string())?;
        let seq = prepared(&seq, &clean_cfg).map_err(|e| format!("{}: {e}", f.display()))?;
        let beliefs = timeline(&mut rec, &seq).map_err(|e| format!("{}: {e}", f.display()))?;
        let by_name = |p: &[f64]| -> BTreeMap<String, f64> {
            names.iter().cloned().zip(p.iter().copied()).collect()
        };
        let Some(last) = beliefs.last() else {
            continue;
        };
        let truth = (!seq.meta.category.is_empty()).then(|| seq.meta.category.clone());
        if json {
            let a = Answer {
                file: f.display().to_string(),
                truth,
                recognized: names[last.best].clone(),
                probabilities: by_name(&last.probabilities),
                timeline: beliefs
                    .iter()
                    .map(|b| Moment {
                        t: b.t,
                        probabilities: by_name(&b.probabilities),
                    })
                    .collect(),
            };
            let line = serde_json::to_string(&a).map_err(|e| e.to_string())?;
            if writeln!(stdout, "{line}").is_err() {
                // The reader went away (`| head`): nothing more to say.
                return Ok(());
            }
        } else {
            let over: Vec<String> = FRACTIONS
                .iter()
                .filter_map(|&fr| {
                    at_fraction(&beliefs, fr).map(|b| {
                        format!(
                            "{:.0} %: {} ({:.2})",
                            fr * 100.0,
                            names[b.best],
                            b.probabilities[b.best]
                        )
                    })
                })
                .collect();
            let truth = truth
                .map(|t| format!(" [labelled {t}]"))
                .unwrap_or_default();
            if writeln!(
                stdout,
                "{}: {} (p = {:.2}){truth}; over time: {}",
                f.display(),
                names[last.best],
                last.probabilities[last.best],
                over.join(", ")
            )
            .is_err()
            {
                return Ok(());
            }
        }
    }
    Ok(())
}
