//! The motion grounding of Sec. IV: what the grammar sees of two people.
//!
//! Per frame and agent: the four arm angles `(s0, s1, e0, e1)` of each arm
//! mapped to Baxter's joints, the hands in the agent's base frame, and the
//! agent's base frame itself; per frame for the pair: agent 2's facing
//! relative to agent 1's (`o`), agent 2's base position in agent 1's base
//! frame seen from above (`x`), the vectors between every pair of hands
//! (`d`), and hand-object vectors when there is an object.
//! `docs/conventions.md` states every frame and sign.
//!
//! ## The arm angles
//!
//! The agent's torso frame: origin between the shoulders, z up (world
//! vertical), x the horizontal normal of the shoulder line, pointing forward,
//! y to the agent's left. In it Baxter's arm chain, without its link offsets,
//! is `R = Rz(m + s0) Ry(s1) Rx(e0) Ry(e1)`, with the mount yaw `m = +45 deg`
//! for the left arm and `-45 deg` for the right (both arms use the same local
//! axes, as in Baxter's URDF). The upper arm points along `Rz(m + s0) Ry(s1) x`
//! and the forearm along `R x`. So, with all angles 0, both segments point
//! horizontally 45 degrees outward from straight ahead: Baxter's zero pose.
//! Signs: `s0 > 0` swings the arm to the agent's left (counter-clockwise
//! seen from above); `s1 > 0` lowers it (a hanging arm has `s1 = +90 deg`);
//! `e0` rolls the forearm's plane about the upper arm; `e1 >= 0` flexes the
//! elbow (`e1 = 90 deg` with `e0 = 0` points the forearm straight down from a
//! horizontal upper arm).
//!
//! Singular poses: for a straight arm (`sin e1 < 1e-9`) `e0` is undefined
//! and is taken from the previous frame of the sequence (0 for the first);
//! for a vertical upper arm `s0` is likewise held from the previous frame.

use glam::{DQuat, DVec2, DVec3};
use serde::{Deserialize, Serialize};

use crate::error::SkeletonError;
use crate::joint::Joint;
use crate::sequence::{Sequence, Skeleton};
use sag_dist::wrap_angle;

/// Left or right arm (of the agent, not of the viewer).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Arm {
    /// The agent's left arm (`l = 1` in the paper).
    Left,
    /// The agent's right arm (`l = 2`).
    Right,
}

impl Arm {
    /// Both arms, left first (the index order used everywhere).
    pub const BOTH: [Arm; 2] = [Arm::Left, Arm::Right];

    /// Baxter's arm-mount yaw in the torso frame.
    pub fn mount_yaw(self) -> f64 {
        match self {
            Arm::Left => std::f64::consts::FRAC_PI_4,
            Arm::Right => -std::f64::consts::FRAC_PI_4,
        }
    }

    /// `(shoulder, elbow, wrist, hand)` joints of this arm.
    pub fn joints(self) -> (Joint, Joint, Joint, Joint) {
        match self {
            Arm::Left => (
                Joint::ShoulderLeft,
                Joint::ElbowLeft,
                Joint::WristLeft,
                Joint::HandLeft,
            ),
            Arm::Right => (
                Joint::ShoulderRight,
                Joint::ElbowRight,
                Joint::WristRight,
                Joint::HandRight,
            ),
        }
    }

    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Baxter-mapped arm angles, radians, in the order `[s0, s1, e0, e1]`.
pub type ArmAngles = [f64; 4];

const SINGULAR: f64 = 1e-9;

/// Unit upper-arm and forearm directions (torso frame) of the given angles:
/// the forward map.
pub fn arm_directions(arm: Arm, angles: ArmAngles) -> (DVec3, DVec3) {
    let [s0, s1, e0, e1] = angles;
    let upper_rot = DQuat::from_rotation_z(arm.mount_yaw() + s0) * DQuat::from_rotation_y(s1);
    let fore_rot = upper_rot * DQuat::from_rotation_x(e0) * DQuat::from_rotation_y(e1);
    (upper_rot * DVec3::X, fore_rot * DVec3::X)
}

/// The angles of an arm whose upper arm and forearm point along `upper` and
/// `fore` (torso frame, any non-zero length): the inverse of
/// [`arm_directions`]. `prev` supplies `s0` and `e0` at singular poses.
/// `s0` and `e0` are wrapped into `(-pi, pi]`, `s1` is in `[-pi/2, pi/2]`,
/// `e1` in `[0, pi]`.
pub fn arm_angles(arm: Arm, upper: DVec3, fore: DVec3, prev: Option<ArmAngles>) -> ArmAngles {
    let u = upper.normalize_or_zero();
    let f = fore.normalize_or_zero();
    let horizontal = u.x.hypot(u.y);
    let psi = if horizontal > SINGULAR {
        u.y.atan2(u.x)
    } else {
        arm.mount_yaw() + prev.map_or(0.0, |p| p[0])
    };
    let s0 = wrap_angle(psi - arm.mount_yaw());
    let s1 = (-u.z).atan2(horizontal);
    // The forearm in the upper-arm frame: (cos e1, sin e1 sin e0, -sin e1 cos e0).
    let fl = DQuat::from_rotation_y(-s1) * (DQuat::from_rotation_z(-psi) * f);
    let sin_e1 = fl.y.hypot(fl.z);
    let e1 = sin_e1.atan2(fl.x);
    let e0 = if sin_e1 > SINGULAR {
        fl.y.atan2(-fl.z)
    } else {
        prev.map_or(0.0, |p| p[2])
    };
    [s0, s1, wrap_angle(e0), e1]
}

/// A planar pose on the floor: the origin of an agent's base frame and the
/// yaw of its x axis (the facing direction).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BaseFrame {
    /// Origin, world frame, on the floor (`z = 0`).
    pub origin: DVec3,
    /// Facing direction, radians from world +x, counter-clockwise.
    pub yaw: f64,
}

impl BaseFrame {
    /// A world point in this frame.
    pub fn to_local(&self, p: DVec3) -> DVec3 {
        DQuat::from_rotation_z(-self.yaw) * (p - self.origin)
    }

    /// A world direction (free vector) in this frame.
    pub fn dir_to_local(&self, v: DVec3) -> DVec3 {
        DQuat::from_rotation_z(-self.yaw) * v
    }

    /// A point of this frame in the world.
    pub fn to_world(&self, p: DVec3) -> DVec3 {
        self.origin + DQuat::from_rotation_z(self.yaw) * p
    }
}

/// How an agent's facing direction was obtained at a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum FacingSource {
    /// The moving direction (the agent walks).
    Moving,
    /// The feet (ankle to foot).
    Feet,
    /// The normal of the hip line.
    Hips,
    /// The normal of the shoulder line.
    Shoulders,
    /// A robot's base pose (a robot grounded as agent 2).
    Robot,
}

/// Parameters of [`ground`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct GroundingConfig {
    /// Above this horizontal speed of the base (m/s) the agent walks and the
    /// facing direction is the moving direction (default 0.3 m/s; slow
    /// walking is about 1 m/s, standing sway below 0.1).
    pub walking_speed: f64,
    /// Half-width of the central difference that estimates the base velocity,
    /// seconds (default 0.2).
    pub velocity_window: f64,
}

impl Default for GroundingConfig {
    fn default() -> Self {
        GroundingConfig {
            walking_speed: 0.3,
            velocity_window: 0.2,
        }
    }
}

/// One agent at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AgentFrame {
    /// `[left, right]` arm angles `[s0, s1, e0, e1]`.
    pub angles: [ArmAngles; 2],
    /// `[left, right]` hand positions in the agent's own base frame.
    pub hands: [DVec3; 2],
    /// The agent's base frame in the world.
    pub base: BaseFrame,
    /// Where the facing direction came from.
    pub facing: FacingSource,
}

/// The relations between the two agents at one frame, all in agent 1's base frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RelationFrame {
    /// Agent 2's facing direction relative to agent 1's, `(-pi, pi]` (0: same
    /// direction; pi: face to face).
    pub o: f64,
    /// Agent 2's base position in agent 1's base frame, seen from above.
    pub x: DVec2,
    /// `d[l][l']`: agent 2's hand `l'` minus agent 1's hand `l` (0 left, 1 right).
    pub d: [[DVec3; 2]; 2],
    /// `object[i][l]`: the object minus agent `i + 1`'s hand `l`, when the
    /// object is seen.
    pub object: Option<[[DVec3; 2]; 2]>,
}

/// The motion grounding Γ of a whole sequence.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Grounding {
    /// Agent 1, per frame.
    pub agent1: Vec<AgentFrame>,
    /// Agent 2, per frame.
    pub agent2: Vec<AgentFrame>,
    /// The pair, per frame.
    pub relations: Vec<RelationFrame>,
}

impl Grounding {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.relations.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.relations.is_empty()
    }
}

fn need(s: &Skeleton, j: Joint, frame: usize, agent: usize) -> Result<DVec3, SkeletonError> {
    s.get(j).ok_or(SkeletonError::MissingJoint {
        frame,
        agent,
        joint: j.name(),
    })
}

/// Yaw of the horizontal normal (forward) of a left-to-right segment.
fn normal_yaw(left: DVec3, right: DVec3) -> Option<f64> {
    let y = (left - right).truncate();
    (y.length() > 1e-6).then(|| (-y.x).atan2(y.y)) // forward = y rotated by -90 deg
}

/// The pelvis: spine base, else the middle of the hips, else the torso joint.
fn pelvis(s: &Skeleton) -> Option<DVec3> {
    s.get(Joint::SpineBase)
        .or_else(|| Some(s.get(Joint::HipLeft)?.lerp(s.get(Joint::HipRight)?, 0.5)))
        .or_else(|| s.get(Joint::SpineMid))
}

/// Facing from the body alone: feet (ankle to foot), else hips, else shoulders.
fn body_facing(s: &Skeleton) -> Option<(f64, FacingSource)> {
    let foot =
        |a: Joint, f: Joint| Some((s.get(f)? - s.get(a)?).truncate()).filter(|v| v.length() > 1e-3);
    let feet: Vec<DVec2> = [
        foot(Joint::AnkleLeft, Joint::FootLeft),
        foot(Joint::AnkleRight, Joint::FootRight),
    ]
    .into_iter()
    .flatten()
    .collect();
    if !feet.is_empty() {
        let v: DVec2 = feet.iter().map(|v| v.normalize()).sum();
        if v.length() > 1e-6 {
            return Some((v.y.atan2(v.x), FacingSource::Feet));
        }
    }
    if let (Some(l), Some(r)) = (s.get(Joint::HipLeft), s.get(Joint::HipRight))
        && let Some(y) = normal_yaw(l, r)
    {
        return Some((y, FacingSource::Hips));
    }
    let (l, r) = (s.get(Joint::ShoulderLeft)?, s.get(Joint::ShoulderRight)?);
    normal_yaw(l, r).map(|y| (y, FacingSource::Shoulders))
}

/// One agent at one frame, given its pelvis velocity (m/s, horizontal) when
/// known, and its previous arm angles (for singular poses).
fn agent_frame(
    s: &Skeleton,
    f: usize,
    agent: usize,
    velocity: Option<DVec2>,
    prev: &mut [Option<ArmAngles>; 2],
    cfg: &GroundingConfig,
) -> Result<AgentFrame, SkeletonError> {
    let p = pelvis(s).ok_or(SkeletonError::MissingJoint {
        frame: f,
        agent,
        joint: Joint::SpineBase.name(),
    })?;
    // Facing: the moving direction when walking (and not walking backwards).
    let (body_yaw, body_src) = body_facing(s).ok_or(SkeletonError::MissingJoint {
        frame: f,
        agent,
        joint: Joint::ShoulderLeft.name(),
    })?;
    let mut facing = (body_yaw, body_src);
    if let Some(v) = velocity
        && v.length() > cfg.walking_speed
    {
        let yaw = v.y.atan2(v.x);
        if wrap_angle(yaw - body_yaw).abs() < std::f64::consts::FRAC_PI_2 {
            facing = (yaw, FacingSource::Moving);
        }
    }
    let base = BaseFrame {
        origin: DVec3::new(p.x, p.y, 0.0),
        yaw: facing.0,
    };
    // Torso frame: z up, x the forward normal of the shoulders.
    let sl = need(s, Joint::ShoulderLeft, f, agent)?;
    let sr = need(s, Joint::ShoulderRight, f, agent)?;
    let torso_yaw = normal_yaw(sl, sr).ok_or(SkeletonError::MissingJoint {
        frame: f,
        agent,
        joint: Joint::ShoulderLeft.name(),
    })?;
    let to_torso = DQuat::from_rotation_z(-torso_yaw);
    let mut angles = [[0.0; 4]; 2];
    let mut hands = [DVec3::ZERO; 2];
    for arm in Arm::BOTH {
        let (sh, el, wr, ha) = arm.joints();
        let shoulder = need(s, sh, f, agent)?;
        let elbow = need(s, el, f, agent)?;
        let hand = need(s, ha, f, agent)?;
        let wrist = s.get(wr).unwrap_or(hand);
        let a = arm_angles(
            arm,
            to_torso * (elbow - shoulder),
            to_torso * (wrist - elbow),
            prev[arm.index()],
        );
        prev[arm.index()] = Some(a);
        angles[arm.index()] = a;
        hands[arm.index()] = base.to_local(hand);
    }
    Ok(AgentFrame {
        angles,
        hands,
        base,
        facing: facing.1,
    })
}

fn ground_agent(
    seq: &Sequence,
    frames: &[Skeleton],
    agent: usize,
    cfg: &GroundingConfig,
) -> Result<Vec<AgentFrame>, SkeletonError> {
    let n = frames.len();
    let pelvises: Vec<DVec3> = frames
        .iter()
        .enumerate()
        .map(|(f, s)| {
            pelvis(s).ok_or(SkeletonError::MissingJoint {
                frame: f,
                agent,
                joint: Joint::SpineBase.name(),
            })
        })
        .collect::<Result<_, _>>()?;
    let mut out = Vec::with_capacity(n);
    let mut prev: [Option<ArmAngles>; 2] = [None, None];
    for (f, s) in frames.iter().enumerate() {
        // The base velocity: a central difference over the window.
        let t = seq.timestamps[f];
        let lo = (0..=f)
            .rev()
            .find(|&g| t - seq.timestamps[g] >= cfg.velocity_window)
            .unwrap_or(0);
        let hi = (f..n)
            .find(|&g| seq.timestamps[g] - t >= cfg.velocity_window)
            .unwrap_or(n - 1);
        let dt = seq.timestamps[hi] - seq.timestamps[lo];
        let velocity = (dt > 0.0).then(|| (pelvises[hi] - pelvises[lo]).truncate() / dt);
        out.push(agent_frame(s, f, agent, velocity, &mut prev, cfg)?);
    }
    Ok(out)
}

/// The relations of the pair at one frame (see [`RelationFrame`]), from
/// both agents' frames and the object's centre when it is seen.
pub fn relation_frame(a1: &AgentFrame, a2: &AgentFrame, object: Option<DVec3>) -> RelationFrame {
    let b1 = a1.base;
    let world_hands = |a: &AgentFrame| [a.base.to_world(a.hands[0]), a.base.to_world(a.hands[1])];
    let (h1, h2) = (world_hands(a1), world_hands(a2));
    let mut d = [[DVec3::ZERO; 2]; 2];
    for (l, row) in d.iter_mut().enumerate() {
        for (lp, v) in row.iter_mut().enumerate() {
            *v = b1.dir_to_local(h2[lp] - h1[l]);
        }
    }
    let object = object.map(|p| {
        [
            [b1.dir_to_local(p - h1[0]), b1.dir_to_local(p - h1[1])],
            [b1.dir_to_local(p - h2[0]), b1.dir_to_local(p - h2[1])],
        ]
    });
    RelationFrame {
        o: wrap_angle(a2.base.yaw - b1.yaw),
        x: b1.to_local(a2.base.origin).truncate(),
        d,
        object,
    }
}

/// The grounding of one agent frame by frame, as frames arrive: what online
/// inference needs, at a constant cost per frame. It equals [`ground`]'s
/// except for the walking test, which can only look back: the base
/// velocity is the difference over the last `2 * velocity_window` seconds
/// (the span of [`ground`]'s central difference) instead of the window
/// either side of the frame.
#[derive(Debug, Clone)]
pub struct OnlineGrounder {
    cfg: GroundingConfig,
    agent: usize,
    frames: usize,
    prev: [Option<ArmAngles>; 2],
    /// `(t, pelvis)` of the frames within the velocity span, oldest first.
    pelvises: std::collections::VecDeque<(f64, DVec3)>,
}

impl OnlineGrounder {
    /// A grounder for agent `agent` (1 or 2, used in errors).
    pub fn new(agent: usize, cfg: GroundingConfig) -> Self {
        OnlineGrounder {
            cfg,
            agent,
            frames: 0,
            prev: [None, None],
            pelvises: std::collections::VecDeque::new(),
        }
    }

    /// Frames grounded so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Grounds the next frame, taken at `t` seconds. A frame that cannot be
    /// grounded (a joint missing) is an error naming the frame and the
    /// joint, and leaves the grounder as it was.
    pub fn push(&mut self, t: f64, s: &Skeleton) -> Result<AgentFrame, SkeletonError> {
        let f = self.frames;
        let p = pelvis(s).ok_or(SkeletonError::MissingJoint {
            frame: f,
            agent: self.agent,
            joint: Joint::SpineBase.name(),
        })?;
        let span = 2.0 * self.cfg.velocity_window;
        // The oldest pelvis at least `span` back (or the oldest there is).
        while self.pelvises.len() > 1 && t - self.pelvises[1].0 >= span {
            self.pelvises.pop_front();
        }
        let velocity = self.pelvises.front().and_then(|&(t0, p0)| {
            let dt = t - t0;
            (dt > 0.0).then(|| (p - p0).truncate() / dt)
        });
        let mut prev = self.prev;
        let frame = agent_frame(s, f, self.agent, velocity, &mut prev, &self.cfg)?;
        self.prev = prev;
        self.pelvises.push_back((t, p));
        self.frames += 1;
        Ok(frame)
    }
}

/// Grounds a whole sequence. Needs, in every frame and for both agents, the
/// shoulders, elbows and hands (wrists are used for the forearm when present),
/// and a pelvis (spine base, hips or torso). Clean the sequence first
/// ([`crate::clean::clean`]) to fill short gaps.
pub fn ground(seq: &Sequence, cfg: &GroundingConfig) -> Result<Grounding, SkeletonError> {
    seq.validate()?;
    let agent1 = ground_agent(seq, &seq.agent1, 1, cfg)?;
    let agent2 = ground_agent(seq, &seq.agent2, 2, cfg)?;
    let relations = (0..seq.len())
        .map(|f| {
            let object = seq.object.as_ref().and_then(|o| o[f]);
            relation_frame(&agent1[f], &agent2[f], object)
        })
        .collect();
    Ok(Grounding {
        agent1,
        agent2,
        relations,
    })
}
