//! The canonical sequence format of sag, version 1: plain text, one frame per
//! line. The full specification is `docs/formats.md`; keep them in step.

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;

use crate::error::{SkeletonError, parse_finite};
use crate::joint::{Joint, Tracking};
use crate::sequence::{Labels, Meta, Sequence, Skeleton};

/// The first line of every file.
pub const MAGIC: &str = "sag-sequence";
/// The version this crate writes (and the only one it reads).
pub const VERSION: u32 = 1;
/// The usual file extension.
pub const EXTENSION: &str = "sagseq";

/// Writes a sequence in the canonical format. Only the joints present in the
/// sequence are written (in vocabulary order). Refuses a sequence that breaks
/// its invariants, or whose labels contain white space or `|`.
pub fn to_string(seq: &Sequence) -> Result<String, SkeletonError> {
    let invalid = |message: String| SkeletonError::Invalid {
        name: seq.meta.name.clone(),
        message,
    };
    seq.validate()?;
    for (what, text) in [("name", &seq.meta.name), ("source", &seq.meta.source)] {
        if text.contains('\n') || text.trim() != text {
            return Err(invalid(format!(
                "{what} must be one line without surrounding spaces"
            )));
        }
    }
    if !is_token(&seq.meta.category) {
        return Err(invalid("category must be one word".into()));
    }
    if let Some(l) = &seq.labels
        && let Some(bad) = l
            .agent1
            .iter()
            .chain(&l.agent2)
            .chain(&l.joint)
            .find(|s| !is_token(s))
    {
        return Err(invalid(format!(
            "label {bad:?} must be one word without '|'"
        )));
    }
    let joints = seq.joints_present();
    let mut out = String::with_capacity(64 + seq.len() * joints.len() * 2 * 40);
    let names: Vec<&str> = joints.iter().map(|j| j.name()).collect();
    // Writing to a String cannot fail; the results are ignored on purpose.
    let _ = writeln!(out, "{MAGIC} {VERSION}");
    let _ = writeln!(out, "name {}", seq.meta.name);
    let _ = writeln!(out, "category {}", seq.meta.category);
    let _ = writeln!(out, "source {}", seq.meta.source);
    let _ = writeln!(out, "fps {}", seq.fps);
    let _ = writeln!(out, "joints {}", names.join(" "));
    let _ = writeln!(
        out,
        "object {}",
        if seq.object.is_some() { "yes" } else { "no" }
    );
    let _ = writeln!(
        out,
        "labels {}",
        if seq.labels.is_some() { "yes" } else { "no" }
    );
    let _ = writeln!(out, "frames {}", seq.len());
    for f in 0..seq.len() {
        let _ = write!(out, "{}", seq.timestamps[f]);
        for s in [&seq.agent1[f], &seq.agent2[f]] {
            out.push_str(" |");
            for &j in &joints {
                let js = s.joint(j);
                let p = js.position;
                let _ = write!(out, " {} {} {} {}", p.x, p.y, p.z, js.tracking.code());
            }
        }
        if let Some(o) = &seq.object {
            match o[f] {
                Some(p) => {
                    let _ = write!(out, " | {} {} {}", p.x, p.y, p.z);
                }
                None => out.push_str(" | - - -"),
            }
        }
        if let Some(l) = &seq.labels {
            let _ = write!(out, " | {} {} {}", l.agent1[f], l.agent2[f], l.joint[f]);
        }
        out.push('\n');
    }
    Ok(out)
}

fn is_token(s: &str) -> bool {
    !s.is_empty() && !s.contains(char::is_whitespace) && !s.contains('|')
}

/// Writes `seq` to `path` atomically: to a temporary file beside it, then
/// renamed over `path`, so a failure never leaves a half-written file.
pub fn write_file(path: &Path, seq: &Sequence) -> Result<(), SkeletonError> {
    let text = to_string(seq)?;
    let file_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{file_name}.tmp-{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| SkeletonError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        SkeletonError::io(path, e)
    })
}

/// Reads a file in the canonical format.
pub fn read_file(path: &Path) -> Result<Sequence, SkeletonError> {
    let text = std::fs::read_to_string(path).map_err(|e| SkeletonError::io(path, e))?;
    from_str(&text, path)
}

/// Parses the canonical format; `path` is only used in error messages.
pub fn from_str(text: &str, path: &Path) -> Result<Sequence, SkeletonError> {
    let err = |line: usize, field: &str, message: String| {
        SkeletonError::parse(path, line, field, message)
    };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
    let mut header = |key: &str| -> Result<(usize, String), SkeletonError> {
        match lines.next() {
            Some((n, l)) => {
                let (k, v) = l.split_once(' ').unwrap_or((l, ""));
                if k != key {
                    return Err(err(
                        n,
                        key,
                        format!("expected a line starting with {key:?}, found {l:?}"),
                    ));
                }
                Ok((n, v.to_owned()))
            }
            None => Err(err(0, key, "file ends before this header line".into())),
        }
    };
    let (n, version) = header(MAGIC)?;
    if version.trim() != VERSION.to_string() {
        return Err(err(
            n,
            "version",
            format!(
                "unknown version {:?}; this reader knows {VERSION}",
                version.trim()
            ),
        ));
    }
    let (_, name) = header("name")?;
    let (n_cat, category) = header("category")?;
    if !is_token(&category) {
        return Err(err(n_cat, "category", "must be one word".into()));
    }
    let (_, source) = header("source")?;
    let (n, fps) = header("fps")?;
    let fps = parse_finite(fps.trim()).map_err(|m| err(n, "fps", m))?;
    if fps <= 0.0 {
        return Err(err(n, "fps", "must be positive".into()));
    }
    let (n, joint_names) = header("joints")?;
    let mut joints = Vec::new();
    for name in joint_names.split_whitespace() {
        let j = Joint::from_name(name)
            .ok_or_else(|| err(n, "joints", format!("unknown joint {name:?}")))?;
        if joints.contains(&j) {
            return Err(err(n, "joints", format!("joint {name:?} listed twice")));
        }
        joints.push(j);
    }
    let yes_no = |n: usize, key: &str, v: &str| match v.trim() {
        "yes" => Ok(true),
        "no" => Ok(false),
        other => Err(err(n, key, format!("expected yes or no, found {other:?}"))),
    };
    let (n, v) = header("object")?;
    let has_object = yes_no(n, "object", &v)?;
    let (n, v) = header("labels")?;
    let has_labels = yes_no(n, "labels", &v)?;
    let (n, v) = header("frames")?;
    let frames: usize = v
        .trim()
        .parse()
        .map_err(|_| err(n, "frames", format!("{:?} is not a frame count", v.trim())))?;
    // One line per frame: never reserve more than the text can hold.
    let frames_cap = frames.min(text.lines().count());
    let mut seq = Sequence {
        meta: Meta {
            name,
            category,
            source,
        },
        fps,
        timestamps: Vec::with_capacity(frames_cap),
        agent1: Vec::with_capacity(frames_cap),
        agent2: Vec::with_capacity(frames_cap),
        object: has_object.then(|| Vec::with_capacity(frames_cap)),
        labels: has_labels.then(Labels::default),
    };
    let groups_expected = 3 + usize::from(has_object) + usize::from(has_labels);
    let mut last_line = n;
    for (n, line) in lines {
        last_line = n;
        if seq.len() == frames {
            if line.trim().is_empty() {
                continue;
            }
            return Err(err(
                n,
                "frames",
                format!("more frame lines than the {frames} announced"),
            ));
        }
        let groups: Vec<&str> = line.split('|').collect();
        if groups.len() != groups_expected {
            return Err(err(
                n,
                "line",
                format!(
                    "expected {groups_expected} groups separated by '|', found {}",
                    groups.len()
                ),
            ));
        }
        let t = parse_finite(groups[0].trim()).map_err(|m| err(n, "time", m))?;
        seq.timestamps.push(t);
        for (a, g) in groups[1..3].iter().enumerate() {
            let tok: Vec<&str> = g.split_whitespace().collect();
            if tok.len() != 4 * joints.len() {
                return Err(err(
                    n,
                    &format!("agent{}", a + 1),
                    format!(
                        "expected {} values (x y z state per joint), found {}",
                        4 * joints.len(),
                        tok.len()
                    ),
                ));
            }
            let mut s = Skeleton::default();
            for (k, &j) in joints.iter().enumerate() {
                let mut p = [0.0; 3];
                for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                    p[c] = parse_finite(tok[4 * k + c])
                        .map_err(|m| err(n, &format!("agent{}.{}.{axis}", a + 1, j.name()), m))?;
                }
                let tracking = Tracking::from_code(tok[4 * k + 3]).ok_or_else(|| {
                    err(
                        n,
                        &format!("agent{}.{}.state", a + 1, j.name()),
                        format!("{:?} is not T, I or M", tok[4 * k + 3]),
                    )
                })?;
                *s.joint_mut(j) = crate::sequence::JointState {
                    position: DVec3::from_array(p),
                    tracking,
                };
            }
            if a == 0 {
                seq.agent1.push(s);
            } else {
                seq.agent2.push(s);
            }
        }
        let mut next = 3;
        if let Some(track) = &mut seq.object {
            let tok: Vec<&str> = groups[next].split_whitespace().collect();
            next += 1;
            if tok.len() != 3 {
                return Err(err(
                    n,
                    "object",
                    format!("expected 3 values, found {}", tok.len()),
                ));
            }
            if tok == ["-", "-", "-"] {
                track.push(None);
            } else {
                let mut p = [0.0; 3];
                for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                    p[c] =
                        parse_finite(tok[c]).map_err(|m| err(n, &format!("object.{axis}"), m))?;
                }
                track.push(Some(DVec3::from_array(p)));
            }
        }
        if let Some(labels) = &mut seq.labels {
            let tok: Vec<&str> = groups[next].split_whitespace().collect();
            if tok.len() != 3 {
                return Err(err(
                    n,
                    "labels",
                    format!("expected 3 labels, found {}", tok.len()),
                ));
            }
            labels.agent1.push(tok[0].to_owned());
            labels.agent2.push(tok[1].to_owned());
            labels.joint.push(tok[2].to_owned());
        }
    }
    if seq.len() != frames {
        return Err(err(
            last_line,
            "frames",
            format!(
                "file ends after {} of the {frames} frames announced",
                seq.len()
            ),
        ));
    }
    seq.check().map_err(|m| err(0, "sequence", m))?;
    Ok(seq)
}
