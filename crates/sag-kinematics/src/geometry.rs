//! Collision geometry: capsules for the robot and for a human body, exact
//! capsule distances in f64, and the robot's self-collision pairs.
//!
//! Capsule distances use the exact closest points of two segments
//! (parry3d-f64's implementation of Ericson's clamped solution, Real-Time
//! Collision Detection, sec. 5.1.9), in f64: GJK in f32 is off by about
//! 1e-5 m, too much for a safety margin checked at the millimetre.

use glam::DVec3;

use crate::KinematicsError;

/// A capsule: the points within `radius` of the segment `a`-`b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Capsule {
    /// What it covers, e.g. `left_upper_elbow` or `human_torso`.
    pub name: String,
    /// The URDF link it stands for (for self-collision filtering), if a robot part.
    pub link: Option<String>,
    /// One end of the axis.
    pub a: DVec3,
    /// The other end.
    pub b: DVec3,
    /// Radius, metres.
    pub radius: f64,
}

/// Closest points of segments `p1-q1` and `p2-q2`: `(s, t)` with the points
/// `p1 + s (q1 - p1)` and `p2 + t (q2 - p2)`, `s, t` in `[0, 1]`. Computed by
/// parry3d-f64's segment-segment closest points (Ericson's clamped solution)
/// in f64.
pub fn closest_on_segments(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (f64, f64) {
    use parry3d_f64::shape::SegmentPointLocation as L;
    let (l1, l2) =
        parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD(
            (&p1, &q1),
            (&p2, &q2),
        );
    let param = |l: L| match l {
        L::OnVertex(0) => 0.0,
        L::OnVertex(_) => 1.0,
        L::OnEdge(w) => w[1],
    };
    (param(l1), param(l2))
}

impl Capsule {
    /// Signed distance between the surfaces (negative when they overlap),
    /// and the closest points of the two axes.
    pub fn distance(&self, other: &Capsule) -> (f64, DVec3, DVec3) {
        let (s, t) = closest_on_segments(self.a, self.b, other.a, other.b);
        let p = self.a + (self.b - self.a) * s;
        let q = other.a + (other.b - other.a) * t;
        ((p - q).length() - self.radius - other.radius, p, q)
    }
}

/// The link pairs an SRDF disables for self-collision checking.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DisabledPairs {
    /// Every pair the SRDF lists, each with its lesser name first, sorted,
    /// for [`DisabledPairs::contains`]: a controller's scene and the
    /// collision guard ask about every pair of an arm's capsules and the
    /// robot's others on every solve and command, and Baxter's SRDF lists
    /// 398.
    pairs: Vec<(String, String)>,
}

/// The embedded Baxter SRDF.
pub const BAXTER_SRDF: &str = include_str!("../robots/baxter/baxter_manipulation.srdf");

impl DisabledPairs {
    /// Reads every `<disable_collisions link1=".." link2=".."/>` of an SRDF
    /// with an XML parser (quick-xml); a `robot_name/` prefix on link names
    /// is dropped. `origin` names the text in errors, which give the line.
    pub fn from_srdf(text: &str, origin: &str) -> Result<DisabledPairs, KinematicsError> {
        use quick_xml::events::Event;
        let line_of = |pos: u64| {
            1 + text.as_bytes()[..(pos as usize).min(text.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
        };
        let mut reader = quick_xml::Reader::from_str(text);
        let mut pairs = Vec::new();
        loop {
            let at = reader.buffer_position();
            let err = |message: String| KinematicsError::Srdf {
                origin: origin.to_owned(),
                line: line_of(at),
                message,
            };
            match reader.read_event() {
                Ok(Event::Eof) => break,
                Ok(Event::Empty(e) | Event::Start(e))
                    if e.local_name().as_ref() == b"disable_collisions" =>
                {
                    let link = |key: &str| -> Result<String, KinematicsError> {
                        let a = e
                            .try_get_attribute(key)
                            .map_err(|x| err(x.to_string()))?
                            .ok_or_else(|| err(format!("<disable_collisions> without {key}")))?;
                        let v = a.unescape_value().map_err(|x| err(x.to_string()))?;
                        Ok(v.rsplit('/').next().unwrap_or(&v).to_owned())
                    };
                    let pair = (link("link1")?, link("link2")?);
                    pairs.push(pair);
                }
                Ok(_) => {}
                Err(e) => {
                    return Err(KinematicsError::Srdf {
                        origin: origin.to_owned(),
                        line: line_of(reader.error_position()),
                        message: e.to_string(),
                    });
                }
            }
        }
        Ok(DisabledPairs::new(pairs))
    }

    /// The pairs `pairs` (link names), in either order.
    pub fn new(mut pairs: Vec<(String, String)>) -> DisabledPairs {
        for (a, b) in &mut pairs {
            if *a > *b {
                std::mem::swap(a, b);
            }
        }
        pairs.sort_unstable();
        DisabledPairs { pairs }
    }

    /// The pairs of Baxter's embedded SRDF ([`BAXTER_SRDF`]).
    pub fn baxter() -> Result<DisabledPairs, KinematicsError> {
        DisabledPairs::from_srdf(BAXTER_SRDF, "baxter_manipulation.srdf")
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Whether the pair is disabled, in either order.
    pub fn contains(&self, a: &str, b: &str) -> bool {
        let key = if a <= b { (a, b) } else { (b, a) };
        self.pairs
            .binary_search_by(|(x, y)| (x.as_str(), y.as_str()).cmp(&key))
            .is_ok()
    }
}

/// The capsule pairs to check for self-collision: all pairs of distinct
/// capsules whose links the SRDF does not disable.
pub fn self_collision_pairs(capsules: &[Capsule], disabled: &DisabledPairs) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    for i in 0..capsules.len() {
        for j in i + 1..capsules.len() {
            let allowed = match (&capsules[i].link, &capsules[j].link) {
                (Some(a), Some(b)) => !disabled.contains(a, b),
                _ => true,
            };
            if allowed {
                out.push((i, j));
            }
        }
    }
    out
}

/// Joint positions of a human body, in the robot's base frame (or any frame
/// the robot's capsules share): what the human capsules are built from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanPoints {
    /// Pelvis (spine base).
    pub pelvis: DVec3,
    /// Between the shoulders (spine shoulder or neck).
    pub chest: DVec3,
    /// Head.
    pub head: DVec3,
    /// `[left, right]` shoulders.
    pub shoulders: [DVec3; 2],
    /// `[left, right]` elbows.
    pub elbows: [DVec3; 2],
    /// `[left, right]` wrists (the hands when no wrist is tracked).
    pub wrists: [DVec3; 2],
    /// `[left, right]` hands.
    pub hands: [DVec3; 2],
}

/// Radii of the human capsules, metres (adult means plus clothing).
pub mod human_radii {
    /// Trunk, pelvis to chest.
    pub const TORSO: f64 = 0.15;
    /// Head.
    pub const HEAD: f64 = 0.12;
    /// Upper arm.
    pub const UPPER_ARM: f64 = 0.06;
    /// Forearm.
    pub const FOREARM: f64 = 0.05;
    /// Hand.
    pub const HAND: f64 = 0.06;
}

impl HumanPoints {
    /// The human body as capsules: torso, head, and per arm the upper arm,
    /// forearm and hand.
    pub fn capsules(&self) -> Vec<Capsule> {
        use human_radii as r;
        let cap = |name: &str, a: DVec3, b: DVec3, radius: f64| Capsule {
            name: name.to_owned(),
            link: None,
            a,
            b,
            radius,
        };
        let mut v = vec![
            cap("human_torso", self.pelvis, self.chest, r::TORSO),
            cap("human_head", self.head, self.head, r::HEAD),
        ];
        for (i, side) in ["left", "right"].iter().enumerate() {
            v.push(cap(
                &format!("human_{side}_upper_arm"),
                self.shoulders[i],
                self.elbows[i],
                r::UPPER_ARM,
            ));
            v.push(cap(
                &format!("human_{side}_forearm"),
                self.elbows[i],
                self.wrists[i],
                r::FOREARM,
            ));
            v.push(cap(
                &format!("human_{side}_hand"),
                self.wrists[i],
                self.hands[i],
                r::HAND,
            ));
        }
        v
    }
}
