//! Readers for public two-person skeleton datasets, converting into the world
//! frame of `docs/conventions.md`.
//!
//! Both Kinect generations report joints in the camera frame: x to the
//! sensor's left, y up, z out along the optical axis (right-handed). The
//! world frame here is x forward (the optical axis, levelled), y left, z up:
//! `world = (z_cam, x_cam, y_cam)`. The sensor's height above the floor is not
//! in the files, so the floor is estimated: world z is shifted so that the
//! 5th percentile of all foot-joint heights of both people is 0. The sensor
//! is assumed level (Kinect setups usually are; a pitched sensor tilts the
//! floor by the same angle).

use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::error::{SkeletonError, parse_finite};
use crate::joint::{Joint, Tracking};
use crate::sequence::{JointState, Meta, Sequence, Skeleton};

/// Kinect camera frame to world frame (before levelling to the floor).
pub fn camera_to_world(p: DVec3) -> DVec3 {
    DVec3::new(p.z, p.x, p.y)
}

/// Shifts every position (joints and object) vertically so that the floor,
/// estimated from the feet, is at z = 0. Returns the shift applied (metres;
/// 0 when no foot is present).
pub fn level_to_floor(seq: &mut Sequence) -> f64 {
    let feet = [
        Joint::FootLeft,
        Joint::FootRight,
        Joint::AnkleLeft,
        Joint::AnkleRight,
    ];
    let mut heights: Vec<f64> = seq
        .agent1
        .iter()
        .chain(&seq.agent2)
        .flat_map(|s| feet.iter().filter_map(|&j| s.get(j).map(|p| p.z)))
        .collect();
    if heights.is_empty() {
        return 0.0;
    }
    heights.sort_by(f64::total_cmp);
    let floor = heights[(heights.len() - 1) * 5 / 100];
    for s in seq.agent1.iter_mut().chain(seq.agent2.iter_mut()) {
        for j in &mut s.joints {
            if j.tracking.is_present() {
                j.position.z -= floor;
            }
        }
    }
    if let Some(o) = &mut seq.object {
        for p in o.iter_mut().flatten() {
            p.z -= floor;
        }
    }
    -floor
}

/// The SBU Kinect Interaction dataset (Yun et al., CVPR Workshops 2012).
pub mod sbu {
    use super::*;

    /// Frames per second of the recordings.
    pub const FPS: f64 = 15.0;

    /// The 15 OpenNI joints of a `skeleton_pos.txt` row, in file order.
    pub const JOINTS: [Joint; 15] = [
        Joint::Head,
        Joint::Neck,
        Joint::SpineMid, // OpenNI TORSO
        Joint::ShoulderLeft,
        Joint::ElbowLeft,
        Joint::HandLeft,
        Joint::ShoulderRight,
        Joint::ElbowRight,
        Joint::HandRight,
        Joint::HipLeft,
        Joint::KneeLeft,
        Joint::FootLeft,
        Joint::HipRight,
        Joint::KneeRight,
        Joint::FootRight,
    ];

    /// The category of a class folder code in our vocabulary
    /// ([`crate::vocabulary::sbu_class`]): `05` is `shake-hands`, `07`
    /// `hand-over`, the others keep the dataset's name.
    pub fn category(code: &str) -> Option<&'static str> {
        crate::vocabulary::sbu_class(code).map(|c| c.0)
    }

    /// Reads one `skeleton_pos.txt`. Person A becomes agent 1 and person B
    /// agent 2 (the file does not say who initiates; see
    /// [`Sequence::swap_agents`]). The category comes from the class folder
    /// (`<set>/<class>/<seq>/skeleton_pos.txt`) when it has one of the
    /// dataset's codes (in our vocabulary, [`category`]; the dataset's own
    /// class is kept in `source`), else it is `unknown`. Joints whose three values are
    /// all exactly 0 are marked missing; all others are tracked (the files
    /// carry no confidence).
    pub fn read_file(path: &Path) -> Result<Sequence, SkeletonError> {
        let text = std::fs::read_to_string(path).map_err(|e| SkeletonError::io(path, e))?;
        let parts: Vec<String> = path
            .ancestors()
            .skip(1)
            .take(3)
            .map(|p| {
                p.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            })
            .collect();
        let (seq_id, class, set) = (
            parts.first().cloned().unwrap_or_default(),
            parts.get(1).cloned().unwrap_or_default(),
            parts.get(2).cloned().unwrap_or_default(),
        );
        let (category, source) = match crate::vocabulary::sbu_class(&class) {
            Some((ours, theirs)) => (
                ours,
                format!(
                    "SBU Kinect Interaction v2.0 (Yun et al. 2012), class {class} {theirs}, skeleton_pos.txt"
                ),
            ),
            None => (
                "unknown",
                "SBU Kinect Interaction v2.0 (Yun et al. 2012), skeleton_pos.txt".to_owned(),
            ),
        };
        let meta = Meta {
            name: format!("{set}/{class}/{seq_id}"),
            category: category.to_owned(),
            source,
        };
        from_str(&text, path, meta)
    }

    /// Parses the text of a `skeleton_pos.txt`; `path` is used in errors.
    pub fn from_str(text: &str, path: &Path, meta: Meta) -> Result<Sequence, SkeletonError> {
        let mut seq = Sequence {
            meta,
            fps: FPS,
            ..Sequence::default()
        };
        let mut first_frame = None;
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            if line.trim().is_empty() {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != 91 {
                return Err(SkeletonError::parse(
                    path,
                    n,
                    "row",
                    format!("expected 91 comma-separated values, found {}", fields.len()),
                ));
            }
            let frame =
                parse_finite(fields[0]).map_err(|m| SkeletonError::parse(path, n, "frame", m))?;
            let first = *first_frame.get_or_insert(frame);
            seq.timestamps.push((frame - first) / FPS);
            for (p, person) in ["A", "B"].iter().enumerate() {
                let mut s = Skeleton::default();
                for (k, &j) in JOINTS.iter().enumerate() {
                    let mut v = [0.0; 3];
                    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                        let f = 1 + p * 45 + k * 3 + c;
                        v[c] = parse_finite(fields[f]).map_err(|m| {
                            SkeletonError::parse(
                                path,
                                n,
                                format!("field {} ({person}.{}.{axis})", f + 1, j.name()),
                                m,
                            )
                        })?;
                    }
                    if v == [0.0; 3] {
                        continue;
                    }
                    // The dataset's conversion to millimetres in the camera frame.
                    let cam_mm = DVec3::new(
                        1280.0 - 2560.0 * v[0],
                        960.0 - 1920.0 * v[1],
                        v[2] * 10000.0 / 7.8125,
                    );
                    *s.joint_mut(j) = JointState {
                        position: camera_to_world(cam_mm / 1000.0),
                        tracking: Tracking::Tracked,
                    };
                }
                if p == 0 {
                    seq.agent1.push(s);
                } else {
                    seq.agent2.push(s);
                }
            }
        }
        if seq.is_empty() {
            return Err(SkeletonError::parse(path, 0, "file", "no frames"));
        }
        seq.check()
            .map_err(|m| SkeletonError::parse(path, 0, "sequence", m))?;
        level_to_floor(&mut seq);
        Ok(seq)
    }

    /// Every `skeleton_pos.txt` below `root`, sorted by path.
    pub fn find_files(root: &Path) -> Result<Vec<PathBuf>, SkeletonError> {
        let mut out = Vec::new();
        let mut stack = vec![root.to_path_buf()];
        while let Some(dir) = stack.pop() {
            let entries = std::fs::read_dir(&dir).map_err(|e| SkeletonError::io(&dir, e))?;
            for e in entries {
                let path = e.map_err(|e| SkeletonError::io(&dir, e))?.path();
                if path.is_dir() {
                    stack.push(path);
                } else if path.file_name().is_some_and(|n| n == "skeleton_pos.txt") {
                    out.push(path);
                }
            }
        }
        out.sort();
        Ok(out)
    }

    /// Reads a whole dataset folder (or a single file), labelled by class folder.
    pub fn read(path: &Path) -> Result<Vec<Sequence>, SkeletonError> {
        if path.is_file() {
            return Ok(vec![read_file(path)?]);
        }
        find_files(path)?.iter().map(|f| read_file(f)).collect()
    }
}

/// NTU RGB+D `.skeleton` files (Shahroudy et al., CVPR 2016): Kinect v2, 25
/// joints, several bodies per frame, 30 frames per second.
pub mod ntu {
    use super::*;

    /// Frames per second.
    pub const FPS: f64 = 30.0;

    /// Category of an action code (`A001`..`A120`) in our vocabulary
    /// ([`crate::vocabulary::ntu_class`]): `A058` is `shake-hands`, `A056`
    /// `hand-over`, the other mutual actions keep their names, the rest are
    /// `ntu-aNNN`.
    pub fn category(action: u32) -> String {
        crate::vocabulary::ntu_class(action).0
    }

    /// The action number in a file name like `S001C001P001R001A058.skeleton`.
    pub fn action_of(path: &Path) -> Option<u32> {
        let stem = path.file_stem()?.to_str()?;
        let i = stem.rfind('A')?;
        stem[i + 1..].parse().ok()
    }

    struct Lines<'a> {
        path: &'a Path,
        inner: std::iter::Enumerate<std::str::Lines<'a>>,
        last: usize,
    }

    impl<'a> Lines<'a> {
        fn next_line(&mut self, what: &str) -> Result<(usize, &'a str), SkeletonError> {
            match self.inner.next() {
                Some((i, l)) => {
                    self.last = i + 1;
                    Ok((i + 1, l))
                }
                None => Err(SkeletonError::parse(
                    self.path,
                    self.last,
                    what,
                    "file ends here (truncated)",
                )),
            }
        }

        fn count(&mut self, what: &str) -> Result<usize, SkeletonError> {
            let (n, l) = self.next_line(what)?;
            l.trim().parse().map_err(|_| {
                SkeletonError::parse(self.path, n, what, format!("{:?} is not a count", l.trim()))
            })
        }
    }

    /// Reads a `.skeleton` file and keeps the two bodies seen in the most
    /// frames: the one that appears first in the file becomes agent 1. A
    /// frame without one of them leaves that agent's joints missing.
    /// Tracking states map 2 -> tracked, 1 -> inferred, 0 -> missing.
    pub fn read_file(path: &Path) -> Result<Sequence, SkeletonError> {
        let text = std::fs::read_to_string(path).map_err(|e| SkeletonError::io(path, e))?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (category, source) = match action_of(path) {
            Some(a) => {
                let (ours, theirs) = crate::vocabulary::ntu_class(a);
                (
                    ours,
                    format!("NTU RGB+D (Shahroudy et al. 2016), A{a:03} {theirs}, .skeleton"),
                )
            }
            None => (
                "unknown".to_owned(),
                "NTU RGB+D (Shahroudy et al. 2016), .skeleton".to_owned(),
            ),
        };
        let meta = Meta {
            name: stem,
            category,
            source,
        };
        from_str(&text, path, meta)
    }

    /// Parses the text of a `.skeleton` file; `path` is used in errors.
    pub fn from_str(text: &str, path: &Path, meta: Meta) -> Result<Sequence, SkeletonError> {
        let mut lines = Lines {
            path,
            inner: text.lines().enumerate(),
            last: 0,
        };
        let frames = lines.count("frame count")?;
        if frames == 0 {
            return Err(SkeletonError::parse(path, 1, "frame count", "no frames"));
        }
        // Per frame: (body id, skeleton) for every body.
        // Counts come from the file: never reserve more than its lines can hold.
        let most = text.lines().count();
        let mut raw: Vec<Vec<(u64, Skeleton)>> = Vec::with_capacity(frames.min(most));
        for f in 0..frames {
            let bodies = lines.count(&format!("frame {} body count", f + 1))?;
            let mut list = Vec::with_capacity(bodies.min(most));
            for b in 0..bodies {
                let (n, info) = lines.next_line("body info")?;
                let v: Vec<&str> = info.split_whitespace().collect();
                if v.len() != 10 {
                    return Err(SkeletonError::parse(
                        path,
                        n,
                        format!("frame {} body {} info", f + 1, b + 1),
                        format!("expected 10 values, found {}", v.len()),
                    ));
                }
                let id: u64 = v[0].parse().map_err(|_| {
                    SkeletonError::parse(path, n, "bodyID", format!("{:?} is not a body id", v[0]))
                })?;
                let joints = lines.count("joint count")?;
                if joints != 25 {
                    return Err(SkeletonError::parse(
                        path,
                        lines.last,
                        "joint count",
                        format!("expected 25 joints, found {joints}"),
                    ));
                }
                let mut s = Skeleton::default();
                for j in Joint::ALL {
                    let (n, l) = lines.next_line(j.name())?;
                    let v: Vec<&str> = l.split_whitespace().collect();
                    if v.len() != 12 {
                        return Err(SkeletonError::parse(
                            path,
                            n,
                            j.name(),
                            format!("expected 12 values, found {}", v.len()),
                        ));
                    }
                    let mut p = [0.0; 3];
                    for (c, axis) in ["x", "y", "z"].iter().enumerate() {
                        p[c] = parse_finite(v[c]).map_err(|m| {
                            SkeletonError::parse(path, n, format!("{}.{axis}", j.name()), m)
                        })?;
                    }
                    for (k, name) in [
                        (3, "depthX"),
                        (4, "depthY"),
                        (5, "colorX"),
                        (6, "colorY"),
                        (7, "orientationW"),
                        (8, "orientationX"),
                        (9, "orientationY"),
                        (10, "orientationZ"),
                    ] {
                        parse_finite(v[k]).map_err(|m| {
                            SkeletonError::parse(path, n, format!("{}.{name}", j.name()), m)
                        })?;
                    }
                    let tracking = match v[11] {
                        "2" => Tracking::Tracked,
                        "1" => Tracking::Inferred,
                        "0" => Tracking::Missing,
                        other => {
                            return Err(SkeletonError::parse(
                                path,
                                n,
                                format!("{}.trackingState", j.name()),
                                format!("{other:?} is not 0, 1 or 2"),
                            ));
                        }
                    };
                    *s.joint_mut(j) = JointState {
                        position: camera_to_world(DVec3::from_array(p)),
                        tracking,
                    };
                }
                list.push((id, s));
            }
            raw.push(list);
        }
        if let Some((n, l)) = lines.inner.find(|(_, l)| !l.trim().is_empty()) {
            return Err(SkeletonError::parse(
                path,
                n + 1,
                "end",
                format!("unexpected text after the last frame: {:?}", l.trim()),
            ));
        }
        // The two bodies present in the most frames, in order of first appearance.
        let mut counts: Vec<(u64, usize, usize)> = Vec::new(); // (id, frames, first seen)
        for (f, list) in raw.iter().enumerate() {
            for (id, _) in list {
                match counts.iter_mut().find(|c| c.0 == *id) {
                    Some(c) => c.1 += 1,
                    None => counts.push((*id, 1, f)),
                }
            }
        }
        counts.sort_by(|a, b| b.1.cmp(&a.1).then(a.2.cmp(&b.2)));
        counts.truncate(2);
        counts.sort_by_key(|c| c.2);
        let ids: Vec<u64> = counts.iter().map(|c| c.0).collect();
        let mut seq = Sequence {
            meta,
            fps: FPS,
            ..Sequence::default()
        };
        for (f, list) in raw.iter().enumerate() {
            seq.timestamps.push(f as f64 / FPS);
            let pick = |k: usize| {
                ids.get(k)
                    .and_then(|id| list.iter().find(|(b, _)| b == id))
                    .map(|(_, s)| *s)
                    .unwrap_or_default()
            };
            seq.agent1.push(pick(0));
            seq.agent2.push(pick(1));
        }
        level_to_floor(&mut seq);
        Ok(seq)
    }
}
