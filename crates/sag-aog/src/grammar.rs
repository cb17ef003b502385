//! The ST-AOG of one interaction category, its parse graphs and the
//! posterior of eq. 1-8.

use std::ops::Range;
use std::path::Path;

use sag_skeleton::Agent;
use sag_skeleton::grounding::Grounding;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::features::{action_features, subtask_features};
use crate::model::{ActionModel, FitLimits, SubtaskModel};

/// The `format` field of every grammar file.
pub const FORMAT: &str = "sag-grammar";
/// The version this crate writes and reads.
pub const VERSION: u32 = 1;

/// Errors of this crate.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AogError {
    /// A grammar file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The operating system's word.
        source: std::io::Error,
    },
    /// A grammar file is not valid JSON of the expected shape.
    #[error("{}:{line}:{column}: {message}", path.display())]
    Parse {
        /// The file.
        path: std::path::PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What serde said.
        message: String,
    },
    /// The file is a grammar of another format or version.
    #[error("{}: {what}", path.display())]
    Version {
        /// The file.
        path: std::path::PathBuf,
        /// What was found.
        what: String,
    },
    /// A grammar file whose content does not hold together (tables of the
    /// wrong size, attributes naming hands that do not exist).
    #[error("{}: invalid grammar: {what}", path.display())]
    Content {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        what: String,
    },
    /// A grammar that does not hold together (see [`Grammar::validate`]).
    #[error("invalid grammar: {0}")]
    Invalid(String),
    /// A grammar with a number JSON cannot carry (NaN or infinite): it would
    /// be written as `null` and could not be read back.
    #[error("cannot write the grammar: {0}")]
    NotWritable(String),
    /// A parse or grounding does not fit the grammar.
    #[error("{0}")]
    Mismatch(String),
    /// Graphviz could not render a drawing.
    #[error("{0}")]
    Render(String),
}

/// A temporal parsing interval: frames `range` carry `label`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Interval {
    /// Frames, half-open.
    pub range: Range<usize>,
    /// The joint sub-task or atomic action.
    pub label: usize,
}

/// Merges consecutive equal labels into intervals (the temporal parsing).
pub fn intervals_of(labels: &[usize]) -> Vec<Interval> {
    let mut out: Vec<Interval> = Vec::new();
    for (t, &l) in labels.iter().enumerate() {
        match out.last_mut() {
            Some(last) if last.label == l => last.range.end = t + 1,
            _ => out.push(Interval {
                range: t..t + 1,
                label: l,
            }),
        }
    }
    out
}

/// Per-frame labels of a temporal parsing of `len` frames (frames no interval covers get `usize::MAX`).
pub fn labels_of(intervals: &[Interval], len: usize) -> Vec<usize> {
    let mut out = vec![usize::MAX; len];
    for iv in intervals {
        for t in iv.range.clone() {
            if let Some(x) = out.get_mut(t) {
                *x = iv.label;
            }
        }
    }
    out
}

/// A sequence of parse graphs `pg_t = (c, j_t, s1_t, s2_t)`, as three
/// label sequences (the category is the grammar's).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ParseGraphs {
    /// Joint sub-task per frame.
    pub j: Vec<usize>,
    /// Agent 1's atomic action per frame.
    pub s1: Vec<usize>,
    /// Agent 2's atomic action per frame.
    pub s2: Vec<usize>,
}

impl ParseGraphs {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.j.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.j.is_empty()
    }

    /// The atomic actions of one agent.
    pub fn actions(&self, a: Agent) -> &[usize] {
        match a {
            Agent::One => &self.s1,
            Agent::Two => &self.s2,
        }
    }
}

/// A pruned edge with its probability.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Edge {
    /// From.
    pub from: usize,
    /// To.
    pub to: usize,
    /// Probability.
    pub p: f64,
}

/// The edges kept by ST-AOG construction (Sec. VI-C).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Edges {
    /// "Followed by" between joint sub-tasks (transition >= threshold).
    pub subtask_transitions: Vec<Edge>,
    /// "Followed by" between atomic actions of agent 1 and of agent 2.
    pub action_transitions: [Vec<Edge>; 2],
    /// Joint sub-task -> atomic action of agent 1 and of agent 2 (concurrency >= threshold).
    pub concurrency: [Vec<Edge>; 2],
}

/// How a grammar was learned.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Provenance {
    /// Training sequences.
    pub sequences: usize,
    /// Seed of the learner.
    pub seed: u64,
    /// Log posterior of the training parses under the grammar.
    pub log_posterior: f64,
    /// Free text: learner version and configuration.
    pub notes: String,
    /// Frame rate of the training sequences (their mean), frames per
    /// second: the unit of the duration priors. 0 in grammars written
    /// before it was recorded (readers then assume 15, the rate of SBU and
    /// of the synthetic corpus).
    #[serde(default)]
    pub frame_rate: f64,
}

impl Provenance {
    /// [`Provenance::frame_rate`], or 15 when it was not recorded.
    pub fn frame_rate_or_default(&self) -> f64 {
        if self.frame_rate > 0.0 && self.frame_rate.is_finite() {
            self.frame_rate
        } else {
            15.0
        }
    }
}

/// The ST-AOG of one interaction category.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Grammar {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// The interaction category, e.g. `shake-hands`.
    pub category: String,
    /// Joint sub-tasks `J^c`.
    pub subtasks: Vec<SubtaskModel>,
    /// Atomic actions `S_1^c`, `S_2^c`.
    pub actions: [Vec<ActionModel>; 2],
    /// `p(j_k | j_{k-1})`, rows `from`.
    pub subtask_transitions: Vec<Vec<f64>>,
    /// `p(s_k | s_{k-1})` for agent 1 and agent 2.
    pub action_transitions: [Vec<Vec<f64>>; 2],
    /// `p(s_i | j)`: `concurrency[j][i][s]`.
    pub concurrency: Vec<[Vec<f64>; 2]>,
    /// The pruned graph.
    pub edges: Edges,
    /// How it was learned.
    pub provenance: Provenance,
}

/// The log posterior of eq. 1, term by term (natural logs).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LogPosterior {
    /// Arm motion likelihood of agent 1 and agent 2 (eq. 2-5).
    pub motion: [f64; 2],
    /// Relation likelihood (eq. 6-7).
    pub relation: f64,
    /// Duration prior of joint sub-tasks.
    pub subtask_durations: f64,
    /// Duration priors of the atomic actions of agents 1 and 2.
    pub action_durations: [f64; 2],
    /// Action transitions of agents 1 and 2.
    pub action_transitions: [f64; 2],
    /// Concurrency `sum_t ln p(s1_t | j_t) + ln p(s2_t | j_t)`.
    pub concurrency: f64,
    /// Joint sub-task transitions.
    pub subtask_transitions: f64,
}

impl LogPosterior {
    /// The parsing prior of eq. 8.
    pub fn prior(&self) -> f64 {
        self.subtask_durations
            + self.action_durations[0]
            + self.action_durations[1]
            + self.action_transitions[0]
            + self.action_transitions[1]
            + self.concurrency
            + self.subtask_transitions
    }

    /// The whole of eq. 1 (up to its constant).
    pub fn total(&self) -> f64 {
        self.motion[0] + self.motion[1] + self.relation + self.prior()
    }
}

/// An interval must be non-empty and lie within the grounding's frames.
fn check_range(range: &Range<usize>, frames: usize) -> Result<(), AogError> {
    if range.is_empty() || range.end > frames {
        return Err(AogError::Mismatch(format!(
            "interval {range:?} is empty or not within the {frames} frames"
        )));
    }
    Ok(())
}

fn ln(p: f64) -> f64 {
    if p > 0.0 { p.ln() } else { f64::NEG_INFINITY }
}

impl Grammar {
    /// The same grammar with every motion and relation term's concentration
    /// and shape capped and every duration's sigma floored at `lim` (see
    /// [`FitLimits`]; `min_count` is not used): terms fitted on a few
    /// intervals, widened to score people the grammar was not learned from.
    /// Errors: limits that are not positive numbers.
    pub fn widened(&self, lim: &FitLimits) -> Result<Grammar, AogError> {
        let bad = |e: sag_dist::DistError| AogError::Invalid(format!("widening limits: {e}"));
        let actions = |a: &[ActionModel]| -> Result<Vec<ActionModel>, AogError> {
            a.iter().map(|m| m.widened(lim).map_err(bad)).collect()
        };
        Ok(Grammar {
            subtasks: self
                .subtasks
                .iter()
                .map(|m| m.widened(lim).map_err(bad))
                .collect::<Result<_, _>>()?,
            actions: [actions(&self.actions[0])?, actions(&self.actions[1])?],
            ..self.clone()
        })
    }

    /// Number of joint sub-tasks.
    pub fn subtask_count(&self) -> usize {
        self.subtasks.len()
    }

    /// Number of atomic actions of an agent.
    pub fn action_count(&self, a: Agent) -> usize {
        self.actions[a.index()].len()
    }

    /// ln of the likelihood and duration prior of one atomic-action interval
    /// (the per-interval factor of eq. 5 and of eq. 8's action durations).
    /// Errors: a label the grammar does not have, or an empty interval or one
    /// past the grounding's end.
    pub fn action_interval(
        &self,
        g: &Grounding,
        a: Agent,
        iv: &Interval,
    ) -> Result<(f64, f64), AogError> {
        let k = self.actions[a.index()].len();
        let m = self.actions[a.index()].get(iv.label).ok_or_else(|| {
            AogError::Mismatch(format!(
                "agent {} action label {} of {k}",
                a.index() + 1,
                iv.label
            ))
        })?;
        check_range(&iv.range, g.len())?;
        let f = action_features(g, a, iv.range.clone());
        Ok((
            m.ln_likelihood(&f),
            m.duration.ln_pdf(iv.range.len() as f64),
        ))
    }

    /// ln of the likelihood and duration prior of one joint sub-task
    /// interval; errors as [`Grammar::action_interval`].
    pub fn subtask_interval(&self, g: &Grounding, iv: &Interval) -> Result<(f64, f64), AogError> {
        let m = self.subtasks.get(iv.label).ok_or_else(|| {
            AogError::Mismatch(format!(
                "joint sub-task label {} of {}",
                iv.label,
                self.subtasks.len()
            ))
        })?;
        check_range(&iv.range, g.len())?;
        let f = subtask_features(g, iv.range.clone());
        Ok((
            m.ln_likelihood(&f),
            m.duration.ln_pdf(iv.range.len() as f64),
        ))
    }

    /// Checks that a parse fits the grammar and the grounding.
    pub fn check(&self, g: &Grounding, pg: &ParseGraphs) -> Result<(), AogError> {
        let n = g.len();
        if pg.j.len() != n || pg.s1.len() != n || pg.s2.len() != n {
            return Err(AogError::Mismatch(format!(
                "grounding has {n} frames, parse has {}, {} and {}",
                pg.j.len(),
                pg.s1.len(),
                pg.s2.len()
            )));
        }
        if n == 0 {
            return Err(AogError::Mismatch("empty sequence".into()));
        }
        let bad = |labels: &[usize], k: usize, what: &str| {
            labels.iter().position(|&l| l >= k).map(|t| {
                AogError::Mismatch(format!("frame {t}: {what} label {} of {k}", labels[t]))
            })
        };
        if let Some(e) = bad(&pg.j, self.subtasks.len(), "joint sub-task")
            .or_else(|| bad(&pg.s1, self.actions[0].len(), "agent 1 action"))
            .or_else(|| bad(&pg.s2, self.actions[1].len(), "agent 2 action"))
        {
            return Err(e);
        }
        Ok(())
    }

    /// The log posterior of eq. 1 of a parse of a grounded sequence,
    /// computed from scratch, term by term.
    pub fn log_posterior(&self, g: &Grounding, pg: &ParseGraphs) -> Result<LogPosterior, AogError> {
        self.check(g, pg)?;
        let mut out = LogPosterior::default();
        for a in [Agent::One, Agent::Two] {
            let ivs = intervals_of(pg.actions(a));
            let i = a.index();
            for (k, iv) in ivs.iter().enumerate() {
                let (ll, dur) = self.action_interval(g, a, iv)?;
                out.motion[i] += ll;
                out.action_durations[i] += dur;
                if k > 0 {
                    out.action_transitions[i] +=
                        ln(self.action_transitions[i][ivs[k - 1].label][iv.label]);
                }
            }
        }
        let jivs = intervals_of(&pg.j);
        for (k, iv) in jivs.iter().enumerate() {
            let (ll, dur) = self.subtask_interval(g, iv)?;
            out.relation += ll;
            out.subtask_durations += dur;
            if k > 0 {
                out.subtask_transitions +=
                    ln(self.subtask_transitions[jivs[k - 1].label][iv.label]);
            }
        }
        for t in 0..pg.len() {
            let c = &self.concurrency[pg.j[t]];
            out.concurrency += ln(c[0][pg.s1[t]]) + ln(c[1][pg.s2[t]]);
        }
        Ok(out)
    }

    /// The grammar as JSON (pretty-printed, stable field order). Refused
    /// when the grammar does not hold together, or holds a number JSON
    /// cannot carry (serde_json would write NaN and infinities as `null`,
    /// which no reader takes back): the text is read back before it is
    /// returned, so what is returned is always a readable grammar.
    pub fn to_json(&self) -> Result<String, AogError> {
        self.validate()?;
        let text =
            serde_json::to_string_pretty(self).map_err(|e| AogError::NotWritable(e.to_string()))?;
        Grammar::from_json(&text, Path::new("<grammar>"))
            .map_err(|e| AogError::NotWritable(format!("it would not read back: {e}")))?;
        Ok(text)
    }

    /// Reads a grammar from JSON; `path` is used in errors.
    ///
    /// ```
    /// use std::path::Path;
    /// // A damaged file is refused with its line and column.
    /// let e = sag_aog::Grammar::from_json("{\n  \"format\": ", Path::new("g.json")).unwrap_err();
    /// assert!(e.to_string().starts_with("g.json:2:"));
    /// ```
    pub fn from_json(text: &str, path: &Path) -> Result<Grammar, AogError> {
        #[derive(Deserialize)]
        struct Header {
            format: String,
            version: u32,
        }
        let err = |e: serde_json::Error| AogError::Parse {
            path: path.to_path_buf(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        };
        let h: Header = serde_json::from_str(text).map_err(err)?;
        if h.format != FORMAT {
            return Err(AogError::Version {
                path: path.to_path_buf(),
                what: format!("format {:?} is not {FORMAT:?}", h.format),
            });
        }
        if h.version != VERSION {
            return Err(AogError::Version {
                path: path.to_path_buf(),
                what: format!(
                    "grammar version {} (this program reads {VERSION})",
                    h.version
                ),
            });
        }
        let g: Grammar = serde_json::from_str(text).map_err(err)?;
        g.check_tables().map_err(|what| AogError::Content {
            path: path.to_path_buf(),
            what,
        })?;
        Ok(g)
    }

    /// Structural checks: the sizes of the tables agree with the
    /// dictionaries, probabilities are finite and non-negative, attributes
    /// name hands that exist.
    pub fn validate(&self) -> Result<(), AogError> {
        self.check_tables().map_err(AogError::Invalid)
    }

    fn check_tables(&self) -> Result<(), String> {
        let j = self.subtasks.len();
        let s = [self.actions[0].len(), self.actions[1].len()];
        let square = |m: &Vec<Vec<f64>>, k: usize| {
            m.len() == k
                && m.iter()
                    .all(|r| r.len() == k && r.iter().all(|p| p.is_finite() && *p >= 0.0))
        };
        if j == 0 || s[0] == 0 || s[1] == 0 {
            return Err(
                "a grammar needs at least one joint sub-task and one action per agent".into(),
            );
        }
        if !square(&self.subtask_transitions, j)
            || !square(&self.action_transitions[0], s[0])
            || !square(&self.action_transitions[1], s[1])
        {
            return Err("transition tables do not match the dictionaries".into());
        }
        if self.concurrency.len() != j
            || self
                .concurrency
                .iter()
                .any(|c| c[0].len() != s[0] || c[1].len() != s[1])
        {
            return Err("concurrency tables do not match the dictionaries".into());
        }
        let prob = |p: &f64| p.is_finite() && *p >= 0.0;
        if self
            .concurrency
            .iter()
            .any(|c| !c[0].iter().all(prob) || !c[1].iter().all(prob))
        {
            return Err("concurrency probabilities must be finite and non-negative".into());
        }
        for (j, m) in self.subtasks.iter().enumerate() {
            for r in &m.relations {
                if r.hand > 1 || matches!(r.target, crate::Target::Hand(l) if l > 1) {
                    return Err(format!(
                        "joint sub-task {j}: a relation names hand {} or {:?}; hands are 0 and 1",
                        r.hand, r.target
                    ));
                }
            }
        }
        Ok(())
    }

    /// Writes the grammar file atomically.
    pub fn write_file(&self, path: &Path) -> Result<(), AogError> {
        let text = self.to_json()?;
        let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
        std::fs::write(&tmp, text).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            AogError::Io {
                path: tmp.clone(),
                source: e,
            }
        })?;
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            AogError::Io {
                path: path.to_path_buf(),
                source: e,
            }
        })
    }

    /// Reads a grammar file.
    pub fn read_file(path: &Path) -> Result<Grammar, AogError> {
        let text = std::fs::read_to_string(path).map_err(|e| AogError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Grammar::from_json(&text, path)
    }
}
