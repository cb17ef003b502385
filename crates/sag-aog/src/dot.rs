//! Drawing a grammar in the spirit of the paper's Fig. 8: Graphviz DOT, and
//! SVG or PNG through the `dot` program when it is installed.

use std::fmt::Write as _;
use std::path::Path;
use std::process::{Command, Stdio};

use crate::grammar::{AogError, Grammar};

const COLOURS: [&str; 8] = [
    "#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

impl Grammar {
    /// The grammar as a Graphviz digraph: the category (an OR node over the
    /// joint sub-tasks), each joint sub-task an AND node with its relation
    /// attributes and two OR nodes choosing each agent's atomic action
    /// (concurrency edges with their probabilities), atomic actions as AND
    /// nodes with their motion attributes, and dashed "followed by" edges
    /// with transition probabilities, coloured by their starting node.
    pub fn to_dot(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "digraph \"{}\" {{", self.category.replace('"', "'"));
        let _ = writeln!(
            s,
            "  rankdir=TB; newrank=true; node [fontname=\"Helvetica\", fontsize=11]; edge [fontname=\"Helvetica\", fontsize=9];"
        );
        let _ = writeln!(
            s,
            "  root [label=\"{} (OR)\", shape=ellipse, style=filled, fillcolor=\"#dddddd\"];",
            self.category.replace('"', "'")
        );
        for (j, m) in self.subtasks.iter().enumerate() {
            let mut label = format!(
                "J{j} (AND)\\n{} intervals, {:.1} frames",
                m.count,
                m.duration.median()
            );
            for r in &m.relations {
                let _ = write!(label, "\\n{} ({:.2} m)", r.describe(), r.mean_distance);
            }
            let _ = writeln!(
                s,
                "  j{j} [label=\"{label}\", shape=box, style=\"rounded,filled\", fillcolor=\"#fff2cc\"];"
            );
            let _ = writeln!(s, "  root -> j{j};");
            for i in 0..2 {
                let _ = writeln!(
                    s,
                    "  j{j}_or{i} [label=\"A{} (OR)\", shape=ellipse, fontsize=9];",
                    i + 1
                );
                let _ = writeln!(s, "  j{j} -> j{j}_or{i};");
            }
        }
        for i in 0..2 {
            for (a, m) in self.actions[i].iter().enumerate() {
                let _ = writeln!(
                    s,
                    "  a{i}_{a} [label=\"A{} action {a} (AND)\\n{} intervals, {:.1} frames\\nleft {}, right {}\", shape=box, style=filled, fillcolor=\"{}\"];",
                    i + 1,
                    m.count,
                    m.duration.median(),
                    m.motion[0].word(),
                    m.motion[1].word(),
                    if i == 0 { "#dae8fc" } else { "#d5e8d4" }
                );
            }
            for e in &self.edges.concurrency[i] {
                let _ = writeln!(
                    s,
                    "  j{}_or{i} -> a{i}_{} [label=\"{:.2}\"];",
                    e.from, e.to, e.p
                );
            }
            for e in &self.edges.action_transitions[i] {
                let c = COLOURS[e.from % COLOURS.len()];
                let _ = writeln!(
                    s,
                    "  a{i}_{} -> a{i}_{} [style=dashed, color=\"{c}\", fontcolor=\"{c}\", label=\"{:.2}\", constraint=false];",
                    e.from, e.to, e.p
                );
            }
        }
        for e in &self.edges.subtask_transitions {
            let c = COLOURS[e.from % COLOURS.len()];
            let _ = writeln!(
                s,
                "  j{} -> j{} [style=dashed, color=\"{c}\", fontcolor=\"{c}\", label=\"{:.2}\", constraint=false];",
                e.from, e.to, e.p
            );
        }
        s.push_str("}\n");
        s
    }
}

/// Whether Graphviz's `dot` is on the PATH.
pub fn dot_available() -> bool {
    Command::new("dot")
        .arg("-V")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Renders DOT text to `out` with Graphviz; the format comes from the
/// extension (`svg`, `png`, `pdf`). Errors say what went wrong, including
/// when `dot` is not installed.
pub fn render(dot: &str, out: &Path) -> Result<(), AogError> {
    let fmt = out
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("svg")
        .to_owned();
    let mut child = Command::new("dot")
        .arg(format!("-T{fmt}"))
        .arg("-o")
        .arg(out)
        .stdin(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| AogError::Render(format!("cannot run Graphviz `dot` ({e}); install Graphviz, or render the .dot file elsewhere")))?;
    if let Some(mut stdin) = child.stdin.take() {
        use std::io::Write;
        stdin
            .write_all(dot.as_bytes())
            .map_err(|e| AogError::Render(format!("dot: {e}")))?;
    }
    let output = child
        .wait_with_output()
        .map_err(|e| AogError::Render(format!("dot: {e}")))?;
    if output.status.success() {
        Ok(())
    } else {
        Err(AogError::Render(format!(
            "dot failed: {}",
            String::from_utf8_lossy(&output.stderr).trim()
        )))
    }
}
