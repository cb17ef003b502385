//! A robot's collision model: capsules attached to the links of its URDF,
//! read from a small JSON file, so that the controller works for any serial
//! arm and not only Baxter.
//!
//! Each capsule runs between two anchors, each a point fixed in the frame of
//! a named link (`xyz` in that link's frame, metres). A capsule whose two
//! anchors are on the base (or on links fixed to it) is part of the body; a
//! capsule with an anchor on a moving link moves with the arm that carries
//! it. `link` is the URDF link the capsule stands for in the SRDF's
//! self-collision pairs. The file:
//!
//! ```json
//! {
//!   "format": "sag-collision",
//!   "version": 1,
//!   "capsules": [
//!     { "name": "torso", "link": "torso", "radius": 0.2,
//!       "a": { "link": "base", "xyz": [-0.05, 0, -0.05] },
//!       "b": { "link": "base", "xyz": [-0.05, 0, 0.45] } },
//!     { "name": "right_forearm", "link": "right_upper_forearm", "radius": 0.07,
//!       "a": { "link": "right_lower_elbow" },
//!       "b": { "link": "right_lower_forearm" } }
//!   ]
//! }
//! ```
//!
//! Baxter's ships in `robots/baxter/baxter.collision.json`
//! ([`CollisionModel::baxter`]).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::geometry::Capsule;
use crate::{Chain, KinematicsError, Pose};

/// The `format` field of a collision file.
pub const FORMAT: &str = "sag-collision";
/// The version this crate reads and writes.
pub const VERSION: u32 = 1;

/// The embedded collision model of Baxter.
pub const BAXTER_COLLISION: &str = include_str!("../robots/baxter/baxter.collision.json");

/// A point fixed in a link's frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Anchor {
    /// The URDF link.
    pub link: String,
    /// The point in the link's frame, metres (default the frame's origin).
    #[serde(default)]
    pub xyz: [f64; 3],
}

/// One capsule of a collision model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CapsuleSpec {
    /// A name unique in the model, e.g. `right_forearm`.
    pub name: String,
    /// The URDF link it stands for in the SRDF's pairs (default: `a`'s link).
    #[serde(default)]
    pub link: Option<String>,
    /// One end of the axis.
    pub a: Anchor,
    /// The other end.
    pub b: Anchor,
    /// Radius, metres.
    pub radius: f64,
}

/// A robot's capsules, attached to its links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionModel {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// Free text: where the numbers come from.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
    /// The capsules.
    pub capsules: Vec<CapsuleSpec>,
}

fn bad(origin: &str, message: String) -> KinematicsError {
    KinematicsError::Collision {
        origin: origin.to_owned(),
        message,
    }
}

impl CollisionModel {
    /// Reads a collision file's text; `origin` names it in errors (which
    /// give the line and column of JSON errors, and the capsule otherwise).
    pub fn from_json(text: &str, origin: &str) -> Result<CollisionModel, KinematicsError> {
        let m: CollisionModel = serde_json::from_str(text).map_err(|e| {
            bad(
                origin,
                format!("line {} column {}: {e}", e.line(), e.column()),
            )
        })?;
        if m.format != FORMAT || m.version != VERSION {
            return Err(bad(
                origin,
                format!(
                    "format {:?} version {} is not {FORMAT:?} version {VERSION}",
                    m.format, m.version
                ),
            ));
        }
        m.validate().map_err(|e| bad(origin, e))?;
        Ok(m)
    }

    /// Baxter's embedded model.
    pub fn baxter() -> Result<CollisionModel, KinematicsError> {
        CollisionModel::from_json(BAXTER_COLLISION, "baxter.collision.json (embedded)")
    }

    fn validate(&self) -> Result<(), String> {
        let mut names = std::collections::HashSet::new();
        for c in &self.capsules {
            if !names.insert(c.name.as_str()) {
                return Err(format!("capsule {:?} appears twice", c.name));
            }
            if !(c.radius > 0.0) || !c.radius.is_finite() {
                return Err(format!(
                    "capsule {:?}: radius {} must be positive and finite",
                    c.name, c.radius
                ));
            }
            if c.a.xyz.iter().chain(&c.b.xyz).any(|x| !x.is_finite()) {
                return Err(format!("capsule {:?}: an anchor is not finite", c.name));
            }
        }
        Ok(())
    }

    /// The capsules that move with `chain`: those with an anchor on a
    /// moving link of the chain and both anchors on links of the chain.
    /// Errors: a capsule that mixes this chain's moving links with links the
    /// chain does not have, or no capsule at all (a controller must not run
    /// an arm it cannot check).
    pub fn arm(&self, chain: &Chain) -> Result<ArmCapsules, KinematicsError> {
        let frames = chain.link_frames();
        let find = |a: &Anchor| frames.iter().position(|(n, _)| *n == a.link);
        let mut entries = Vec::new();
        for c in &self.capsules {
            let (ia, ib) = (find(&c.a), find(&c.b));
            let moving = |i: Option<usize>| i.and_then(|i| frames[i].1).is_some();
            if !moving(ia) && !moving(ib) {
                continue;
            }
            let (Some(ia), Some(ib)) = (ia, ib) else {
                return Err(bad(
                    "collision model",
                    format!(
                        "capsule {:?} joins links {:?} and {:?}, not both on the chain {} -> {}",
                        c.name, c.a.link, c.b.link, chain.base, chain.tip
                    ),
                ));
            };
            entries.push(Resolved {
                capsule: c.clone(),
                a: (ia, DVec3::from_array(c.a.xyz), frames[ia].1),
                b: (ib, DVec3::from_array(c.b.xyz), frames[ib].1),
            });
        }
        if entries.is_empty() {
            return Err(bad(
                "collision model",
                format!(
                    "no capsule moves with the chain {} -> {}: its clearance could not be checked",
                    chain.base, chain.tip
                ),
            ));
        }
        Ok(ArmCapsules {
            chain: (chain.base.clone(), chain.tip.clone(), chain.dof()),
            entries,
        })
    }

    /// Every capsule of the robot, in the chains' common base frame, with
    /// each chain at its configuration. Each anchor is placed by the first
    /// chain that has its link; an anchor on a link none of them has is an
    /// error.
    pub fn capsules(&self, chains: &[(&Chain, &[f64])]) -> Result<Vec<Capsule>, KinematicsError> {
        // Per chain: its links (with the joint that moves each) and their poses.
        type Placed = (Vec<(String, Option<usize>)>, Vec<Pose>);
        let mut placed: Vec<Placed> = Vec::new();
        for (chain, q) in chains {
            let mut poses = Vec::new();
            chain.link_poses_into(q, &mut poses)?;
            placed.push((chain.link_frames(), poses));
        }
        let at = |a: &Anchor| -> Result<DVec3, KinematicsError> {
            for (frames, poses) in &placed {
                if let Some(i) = frames.iter().position(|(n, _)| *n == a.link) {
                    return Ok(poses[i].apply(DVec3::from_array(a.xyz)));
                }
            }
            Err(bad(
                "collision model",
                format!("link {:?} is on none of the chains given", a.link),
            ))
        };
        self.capsules
            .iter()
            .map(|c| {
                Ok(Capsule {
                    name: c.name.clone(),
                    link: Some(c.srdf_link().to_owned()),
                    a: at(&c.a)?,
                    b: at(&c.b)?,
                    radius: c.radius,
                })
            })
            .collect()
    }
}

impl CapsuleSpec {
    /// The link the capsule stands for in the SRDF's pairs: `link`, or `a`'s.
    pub fn srdf_link(&self) -> &str {
        self.link.as_deref().unwrap_or(&self.a.link)
    }
}

/// A resolved end at the link poses of its chain.
fn end(poses: &[Pose], (i, p, _): &(usize, DVec3, Option<usize>)) -> DVec3 {
    poses.get(*i).map_or(DVec3::NAN, |pose| pose.apply(*p))
}

#[derive(Debug, Clone, PartialEq)]
struct Resolved {
    capsule: CapsuleSpec,
    /// Index into the chain's link poses, the point in that frame, and the
    /// last moving joint that moves it.
    a: (usize, DVec3, Option<usize>),
    b: (usize, DVec3, Option<usize>),
}

/// The capsules of one arm, resolved against its chain: what the controller
/// recomputes at every candidate configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmCapsules {
    /// Base, tip and degrees of freedom of the chain they were resolved on.
    chain: (String, String, usize),
    entries: Vec<Resolved>,
}

/// One arm capsule at a configuration, with what a clearance gradient needs.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedCapsule {
    /// The capsule.
    pub capsule: Capsule,
    /// The last moving joint that moves each end (`None`: fixed to the base).
    pub moved_by: [Option<usize>; 2],
}

impl ArmCapsules {
    /// Number of capsules.
    pub fn len(&self) -> usize {
        self.entries.len()
    }

    /// Whether there are none (never, for a value built by
    /// [`CollisionModel::arm`]).
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The capsules' names.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.iter().map(|e| e.capsule.name.as_str())
    }

    /// Whether a capsule of this arm has this name.
    pub fn contains(&self, name: &str) -> bool {
        self.names().any(|n| n == name)
    }

    /// The capsules' shapes at `q` without their names and links (empty
    /// and `None`, so nothing but the vector is allocated), in the order of
    /// [`ArmCapsules::place`]: for checks that place an arm at many
    /// configurations and only measure distances.
    pub fn place_shapes(
        &self,
        chain: &Chain,
        q: &[f64],
        poses: &mut Vec<Pose>,
    ) -> Result<Vec<Capsule>, KinematicsError> {
        self.pose_links(chain, q, poses)?;
        Ok(self
            .ends(poses)
            .map(|(e, a, b)| Capsule {
                name: String::new(),
                link: None,
                a,
                b,
                radius: e.capsule.radius,
            })
            .collect())
    }

    /// Each capsule's ends where `poses` (posed by `pose_links`) put them.
    fn ends<'s>(&'s self, poses: &'s [Pose]) -> impl Iterator<Item = (&'s Resolved, DVec3, DVec3)> {
        self.entries
            .iter()
            .map(move |e| (e, end(poses, &e.a), end(poses, &e.b)))
    }

    /// [`ArmCapsules::place`] into `out`, reusing its capsules (names and
    /// all) when it already holds this arm's: nothing is allocated once a
    /// control loop has placed the arm once.
    pub fn place_into(
        &self,
        chain: &Chain,
        q: &[f64],
        poses: &mut Vec<Pose>,
        out: &mut Vec<PlacedCapsule>,
    ) -> Result<(), KinematicsError> {
        let fits = out.len() == self.entries.len()
            && out
                .iter()
                .zip(&self.entries)
                .all(|(o, e)| o.capsule.name == e.capsule.name);
        if !fits {
            *out = self.place(chain, q, poses)?;
            return Ok(());
        }
        self.pose_links(chain, q, poses)?;
        for (o, e) in out.iter_mut().zip(&self.entries) {
            o.capsule.a = end(poses, &e.a);
            o.capsule.b = end(poses, &e.b);
        }
        Ok(())
    }

    /// The poses of `chain`'s links at `q`, after checking that `chain` is
    /// the one these capsules were resolved against.
    fn pose_links(
        &self,
        chain: &Chain,
        q: &[f64],
        poses: &mut Vec<Pose>,
    ) -> Result<(), KinematicsError> {
        let (base, tip, dof) = &self.chain;
        if chain.base != *base || chain.tip != *tip || chain.dof() != *dof {
            return Err(bad(
                "collision model",
                format!(
                    "capsules resolved on the chain {base} -> {tip} ({dof} joints) used with {} -> {} ({} joints)",
                    chain.base,
                    chain.tip,
                    chain.dof()
                ),
            ));
        }
        chain.link_poses_into(q, poses)
    }

    /// The capsules at `q` (the chain this was resolved against), in the
    /// chain's base frame. `poses` is scratch space, kept by the caller so
    /// that a control loop does not allocate.
    pub fn place(
        &self,
        chain: &Chain,
        q: &[f64],
        poses: &mut Vec<Pose>,
    ) -> Result<Vec<PlacedCapsule>, KinematicsError> {
        self.pose_links(chain, q, poses)?;
        Ok(self
            .ends(poses)
            .map(|(e, a, b)| PlacedCapsule {
                capsule: Capsule {
                    name: e.capsule.name.clone(),
                    link: Some(e.capsule.srdf_link().to_owned()),
                    a,
                    b,
                    radius: e.capsule.radius,
                },
                moved_by: [e.a.2, e.b.2],
            })
            .collect())
    }
}

/// Per joint `j`, a bound on how far any point of the arm's capsules that
/// joint `j` moves is from its axis, at every configuration: the chain's
/// length from joint `j` to the last joint `k` that moves the point, plus
/// the point's distance from joint `k` (both fixed by the links' shapes; a
/// capsule's points lie between its ends, which bound them). A joint
/// motion `dq` then moves no point further than `sum r_j |dq_j|`. Empty
/// when the chain cannot be placed (a caller then checks every pair).
///
/// The distal joints' radii are the short ones: a turn of the wrist moves
/// the hand by a few centimetres a radian, a turn of the shoulder by a
/// metre.
pub fn sweep_radii(chain: &Chain, q: &[f64], caps: &[PlacedCapsule]) -> Vec<f64> {
    let rows = capsule_sweep_radii(chain, q, caps);
    let Some(first) = rows.first() else {
        return Vec::new();
    };
    let mut radii = vec![0.0_f64; first.len()];
    for row in &rows {
        for (r, x) in radii.iter_mut().zip(row) {
            *r = r.max(*x);
        }
    }
    radii
}

/// [`sweep_radii`] of each capsule alone: row `c` bounds, per joint, how
/// far any point of `caps[c]` is from that joint's axis (0 for a joint
/// that does not move it). A pair's way moves it no further than its
/// capsule's row weighed by the joints' travel: the upper arm's leaves the
/// elbow and the wrist out, and the forearm's the wrist. Empty when the
/// chain cannot be placed.
pub fn capsule_sweep_radii(chain: &Chain, q: &[f64], caps: &[PlacedCapsule]) -> Vec<Vec<f64>> {
    let mut axes = Vec::new();
    if chain.axes_into(q, &mut axes).is_err() || axes.is_empty() {
        return Vec::new();
    }
    // from[j]: the chain's length from joint 0 to joint j.
    let mut from = vec![0.0; axes.len()];
    for j in 1..axes.len() {
        from[j] = from[j - 1] + (axes[j].1 - axes[j - 1].1).length();
    }
    let mut rows = Vec::with_capacity(caps.len());
    for pc in caps {
        let mut radii = vec![0.0_f64; axes.len()];
        for (end, by) in [pc.capsule.a, pc.capsule.b].into_iter().zip(pc.moved_by) {
            let Some(k) = by else { continue };
            let Some((_, origin)) = axes.get(k) else {
                return Vec::new();
            };
            let offset = (end - *origin).length();
            for j in 0..=k {
                radii[j] = radii[j].max(from[k] - from[j] + offset);
            }
        }
        rows.push(radii);
    }
    rows
}

/// How far any point of the arm's capsules moves at most on the straight
/// line in joint space from `q` to `q1`: [`sweep_radii`] weighed by each
/// joint's travel. Infinite when the chain cannot be placed.
pub fn sweep_between(chain: &Chain, q: &[f64], q1: &[f64], caps: &[PlacedCapsule]) -> f64 {
    sweep_along(&sweep_radii(chain, q, caps), q, q1)
}

/// [`sweep_between`] from radii computed once ([`sweep_radii`] are fixed
/// by the links' shapes, so a control loop need not place the arm for
/// them): each joint's travel weighed by its radius. Infinite when the
/// lengths disagree (as when the radii are empty).
pub fn sweep_along(radii: &[f64], q: &[f64], q1: &[f64]) -> f64 {
    if radii.len() != q.len() || q1.len() != q.len() {
        return f64::INFINITY;
    }
    radii
        .iter()
        .zip(q.iter().zip(q1))
        .map(|(r, (a, b))| r * (b - a).abs())
        .sum()
}
