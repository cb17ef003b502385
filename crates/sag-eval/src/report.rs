//! The evaluation's results: per interaction and method, the means of the
//! per-recording scores; written as `results.json`, `results.csv` and
//! `table.md` (docs/formats.md).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{EvalError, Score};

/// One method on one interaction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodResults {
    /// Mean over the test recordings that have an agent 2 of the mean
    /// joint-angle difference, radians (Table II's figure).
    pub mean_joint_angle_difference: Option<f64>,
    /// Fraction of the test recordings with a purpose whose purpose the
    /// run reached (`None` when none has one).
    pub success_rate: Option<f64>,
    /// Test recordings run.
    pub recordings: usize,
    /// Runs that failed (their figures left out).
    pub failed: usize,
    /// Mean of the mean squared joint jerks, rad^2 / s^6.
    pub mean_squared_jerk: Option<f64>,
    /// Smallest clearance over every run, metres.
    pub min_clearance: Option<f64>,
    /// Limiter interventions over every run (must be 0).
    pub limit_interventions: usize,
    /// Steps of every run at which the robot's own motion brought it within
    /// `d_safe` of the person.
    pub robot_clearance_violations: usize,
    /// The deepest one control step of the robot's own motion took it
    /// into `d_safe`, over every run, metres.
    pub robot_intrusion: f64,
    /// Median over the runs of the median decision time, seconds.
    pub step_time_median_s: Option<f64>,
    /// Largest 99th percentile of a run's decision time, seconds.
    pub step_time_p99_s: Option<f64>,
    /// Mean offline planning time per run, seconds.
    pub planning_seconds: f64,
}

/// One interaction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CategoryResults {
    /// By method name.
    pub methods: BTreeMap<String, MethodResults>,
}

/// Everything: `results.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Results {
    /// By interaction.
    pub categories: BTreeMap<String, CategoryResults>,
    /// The seed of the corpus, the learner and the samplers.
    pub seed: u64,
    /// Every test recording and method.
    pub recordings: Vec<Score>,
}

fn mean(v: impl Iterator<Item = f64>) -> Option<f64> {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| s / n as f64)
}

/// The results of `scores`.
pub fn summarise(scores: &[Score], seed: u64) -> Results {
    let mut by: BTreeMap<(String, String), Vec<&Score>> = BTreeMap::new();
    for s in scores {
        by.entry((s.category.clone(), s.method.clone()))
            .or_default()
            .push(s);
    }
    let mut categories: BTreeMap<String, CategoryResults> = BTreeMap::new();
    for ((c, m), v) in by {
        let with_purpose: Vec<bool> = v.iter().filter_map(|s| s.success).collect();
        let mut medians: Vec<f64> = v.iter().filter_map(|s| s.step_time_median_s).collect();
        medians.sort_by(f64::total_cmp);
        let r = MethodResults {
            mean_joint_angle_difference: mean(
                v.iter().filter_map(|s| s.mean_joint_angle_difference),
            ),
            success_rate: (!with_purpose.is_empty()).then(|| {
                with_purpose.iter().filter(|x| **x).count() as f64 / with_purpose.len() as f64
            }),
            recordings: v.len(),
            failed: v.iter().filter(|s| s.error.is_some()).count(),
            mean_squared_jerk: mean(v.iter().filter_map(|s| s.mean_squared_jerk)),
            min_clearance: v
                .iter()
                .filter_map(|s| s.min_clearance)
                .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.min(x)))),
            limit_interventions: v.iter().map(|s| s.limit_interventions).sum(),
            robot_clearance_violations: v.iter().map(|s| s.robot_clearance_violations).sum(),
            robot_intrusion: v.iter().map(|s| s.robot_intrusion).fold(0.0, f64::max),
            step_time_median_s: medians.get(medians.len() / 2).copied(),
            step_time_p99_s: v
                .iter()
                .filter_map(|s| s.step_time_p99_s)
                .fold(None, |a: Option<f64>, x| Some(a.map_or(x, |a| a.max(x)))),
            planning_seconds: mean(v.iter().map(|s| s.planning_seconds)).unwrap_or(0.0),
        };
        categories.entry(c).or_insert_with(|| CategoryResults {
            methods: BTreeMap::new(),
        });
        if let Some(cat) = categories.get_mut(&v[0].category) {
            cat.methods.insert(m, r);
        }
    }
    Results {
        categories,
        seed,
        recordings: scores.to_vec(),
    }
}

fn num(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| format!("{v:.digits$}"))
}

/// The Markdown tables: mean joint-angle difference (Table II's layout:
/// methods by interactions), success rate, and the other figures per
/// interaction.
pub fn markdown(r: &Results, methods: &[String]) -> String {
    let cats: Vec<&String> = r.categories.keys().collect();
    let mut s = String::new();
    let header = |s: &mut String, title: &str| {
        let _ = writeln!(s, "\n### {title}\n");
        let _ = write!(s, "| Method |");
        for c in &cats {
            let _ = write!(s, " {c} |");
        }
        let _ = writeln!(s);
        let _ = write!(s, "|---|");
        for _ in &cats {
            let _ = write!(s, "---|");
        }
        let _ = writeln!(s);
    };
    let _ = writeln!(s, "## Evaluation (seed {})", r.seed);
    for (title, f) in [
        (
            "Mean joint-angle difference to agent 2, radians (lower is better)",
            (|m: &MethodResults| num(m.mean_joint_angle_difference, 3))
                as fn(&MethodResults) -> String,
        ),
        (
            "Success rate (purpose of the recorded agent 2 reached)",
            |m| num(m.success_rate, 2),
        ),
        ("Mean squared joint jerk, rad^2/s^6", |m| {
            num(m.mean_squared_jerk, 0)
        }),
        ("Smallest clearance, m", |m| num(m.min_clearance, 3)),
        (
            "Deepest one step of the robot's own motion went into d_safe, m",
            |m| num(Some(m.robot_intrusion), 3),
        ),
        ("Limit interventions", |m| m.limit_interventions.to_string()),
        (
            "Steps the robot's own motion came within d_safe of the person",
            |m| m.robot_clearance_violations.to_string(),
        ),
        ("Runs (failed)", |m| {
            format!("{} ({})", m.recordings, m.failed)
        }),
        ("Median decision time, ms", |m| {
            num(m.step_time_median_s.map(|x| x * 1e3), 2)
        }),
    ] {
        header(&mut s, title);
        for m in methods {
            let _ = write!(s, "| {m} |");
            for c in &cats {
                let cell = r.categories[*c].methods.get(m).map_or("-".into(), f);
                let _ = write!(s, " {cell} |");
            }
            let _ = writeln!(s);
        }
    }
    s
}

fn csv_field(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

/// `results.csv`: one row per test recording and method.
pub fn csv(scores: &[Score]) -> String {
    let mut s = String::from(
        "category,recording,method,mean_joint_angle_difference,success,mean_squared_jerk,min_clearance,limit_interventions,robot_clearance_violations,robot_intrusion,step_time_median_s,step_time_p99_s,planning_seconds,error\n",
    );
    for r in scores {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.category,
            r.recording,
            r.method,
            csv_field(r.mean_joint_angle_difference),
            r.success.map_or(String::new(), |b| b.to_string()),
            csv_field(r.mean_squared_jerk),
            csv_field(r.min_clearance),
            r.limit_interventions,
            r.robot_clearance_violations,
            r.robot_intrusion,
            csv_field(r.step_time_median_s),
            csv_field(r.step_time_p99_s),
            r.planning_seconds,
            r.error
                .as_deref()
                .map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "'")))
        );
    }
    s
}

/// Writes `results.json`, `results.csv`, `table.md`, `table.svg` and one
/// `difference-CATEGORY.svg` per interaction into `dir`, each whole or not
/// at all.
pub fn write(r: &Results, methods: &[String], dir: &Path) -> Result<(), EvalError> {
    let io = |path: &Path, e: String| EvalError::Io {
        path: path.to_owned(),
        source: std::io::Error::other(e),
    };
    let json = serde_json::to_string_pretty(r)
        .map_err(|e| io(&dir.join("results.json"), e.to_string()))?;
    for (name, text) in [
        ("results.json", json),
        ("results.csv", csv(&r.recordings)),
        ("table.md", markdown(r, methods)),
    ] {
        let path = dir.join(name);
        sag_run::write_text(&path, &text).map_err(|e| io(&path, e.to_string()))?;
    }
    let svg = |name: String, draw: &dyn Fn(&Path) -> Result<(), String>| {
        let path = dir.join(name);
        sag_run::write_atomic(&path, |p| draw(p)).map_err(|e| io(&path, e.to_string()))
    };
    svg("table.svg".into(), &|p| {
        crate::plot::bar_chart(r, methods, p)
    })?;
    for c in r.categories.keys() {
        svg(format!("difference-{c}.svg"), &|p| {
            crate::plot::over_time(&r.recordings, c, methods, p)
        })?;
    }
    Ok(())
}
