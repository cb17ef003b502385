//! A parametric adult body: bone lengths from stature, and the placement of
//! all 25 joints from a few posture parameters.

use glam::{DQuat, DVec3};
use rand::{Rng, RngExt};
use sag_skeleton::{Joint, Skeleton};

/// Segment lengths, metres, constant within a sequence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Stature.
    pub height: f64,
    /// Shoulder joint to elbow.
    pub upper_arm: f64,
    /// Elbow to wrist.
    pub forearm: f64,
    /// Wrist to the hand joint (middle of the palm).
    pub hand: f64,
    /// Half the distance between the shoulder joints.
    pub half_shoulders: f64,
    /// Half the distance between the hip joints.
    pub half_hips: f64,
    /// Hip joint to knee.
    pub thigh: f64,
    /// Knee to ankle.
    pub shin: f64,
    /// Ankle to the foot joint.
    pub foot: f64,
    /// Pelvis (spine base) to the spine-shoulder joint.
    pub trunk: f64,
    /// Spine-shoulder to the head joint.
    pub neck_head: f64,
}

impl Body {
    /// An adult of random stature (1.55 to 1.95 m) whose segment ratios vary
    /// by up to 4 % around the anthropometric means (Drillis and Contini's
    /// segment-length fractions of stature, as tabulated by Winter,
    /// Biomechanics and Motor Control of Human Movement, 2009).
    pub fn random<R: Rng + ?Sized>(rng: &mut R) -> Body {
        let h = rng.random_range(1.55..1.95);
        let mut v = |fraction: f64| h * fraction * rng.random_range(0.96..1.04);
        Body {
            height: h,
            upper_arm: v(0.186),
            forearm: v(0.146),
            hand: v(0.05),
            // Kinect places the shoulder joints about 0.2 H apart (SBU: ~0.30 m).
            half_shoulders: v(0.1),
            half_hips: v(0.0955) * 0.55,
            thigh: v(0.245),
            shin: v(0.246),
            foot: v(0.085),
            trunk: v(0.288),
            neck_head: v(0.105),
        }
    }

    /// Height of the hip joints above the ankles when standing straight.
    pub fn leg(&self) -> f64 {
        self.thigh + self.shin
    }
}

/// Ankle height above the floor.
pub(crate) const ANKLE_HEIGHT: f64 = 0.07;

/// The posture of a body at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Posture {
    /// The point midway between the ankles, on the floor.
    pub feet: DVec3,
    /// Facing direction (yaw of the pelvis), radians.
    pub yaw: f64,
    /// Shin angle from vertical; positive tilts the knee back towards the
    /// body (the crouch of sitting on the floor with the knees up).
    pub shin_tilt: f64,
    /// Thigh elevation above horizontal at the knee, seen from the knee: 90 deg
    /// (standing) puts the hip straight above the knee, 0 (sitting on a chair)
    /// puts it behind the knee at the same height, negative below it.
    pub thigh_elevation: f64,
    /// Forward lean of the trunk from vertical, radians.
    pub lean: f64,
    /// Gait phase (radians) and stride amplitude (radians of leg swing; 0 standing still).
    pub gait: (f64, f64),
}

impl Posture {
    /// Standing straight at `feet`, facing `yaw`.
    pub fn standing(feet: DVec3, yaw: f64) -> Posture {
        Posture {
            feet,
            yaw,
            shin_tilt: 0.0,
            thigh_elevation: std::f64::consts::FRAC_PI_2,
            lean: 0.0,
            gait: (0.0, 0.0),
        }
    }

    /// Sitting on a chair (thighs horizontal, shins vertical), feet at `feet`.
    pub fn chair(feet: DVec3, yaw: f64) -> Posture {
        Posture {
            thigh_elevation: 0.0,
            lean: 0.1,
            ..Posture::standing(feet, yaw)
        }
    }

    /// Sitting on the floor with the knees up.
    pub fn floor(feet: DVec3, yaw: f64) -> Posture {
        Posture {
            shin_tilt: 0.55,
            thigh_elevation: -0.9,
            lean: 0.15,
            ..Posture::standing(feet, yaw)
        }
    }

    /// Component-wise interpolation of the posture angles (bone lengths stay exact).
    pub fn blend(&self, other: &Posture, s: f64) -> Posture {
        let l = |a: f64, b: f64| a + (b - a) * s;
        Posture {
            feet: self.feet.lerp(other.feet, s),
            yaw: self.yaw + angle_diff(other.yaw, self.yaw) * s,
            shin_tilt: l(self.shin_tilt, other.shin_tilt),
            thigh_elevation: l(self.thigh_elevation, other.thigh_elevation),
            lean: l(self.lean, other.lean),
            gait: (l(self.gait.0, other.gait.0), l(self.gait.1, other.gait.1)),
        }
    }
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::TAU);
    if d > std::f64::consts::PI {
        d - std::f64::consts::TAU
    } else {
        d
    }
}

/// The frame of a posed trunk: the positions an arm is attached to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Trunk {
    /// Pelvis (spine base).
    pub(crate) pelvis: DVec3,
    /// Unit forward (horizontal).
    pub(crate) forward: DVec3,
    /// Unit left (horizontal).
    pub(crate) left: DVec3,
    /// Unit trunk axis (pelvis to neck).
    pub(crate) axis: DVec3,
    /// `[left, right]` shoulder joints.
    pub(crate) shoulders: [DVec3; 2],
}

/// Poses the legs and trunk and writes them into `s`; returns the trunk frame.
pub(crate) fn pose_trunk(body: &Body, p: &Posture, s: &mut Skeleton) -> Trunk {
    let forward = DVec3::new(p.yaw.cos(), p.yaw.sin(), 0.0);
    let left = DVec3::new(-p.yaw.sin(), p.yaw.cos(), 0.0);
    let up = DVec3::Z;
    let (phase, stride) = p.gait;
    let mut hips = [DVec3::ZERO; 2];
    let mut legs = [(DVec3::ZERO, DVec3::ZERO, DVec3::ZERO); 2];
    for (k, side) in [1.0, -1.0].into_iter().enumerate() {
        let swing = stride * (phase + if k == 0 { 0.0 } else { std::f64::consts::PI }).sin();
        let ankle = p.feet + side * body.half_hips * left + up * ANKLE_HEIGHT;
        // Walking: the leg swings about the hip instead (ankles leave the floor a little).
        let knee = ankle + body.shin * (up * p.shin_tilt.cos() - forward * p.shin_tilt.sin());
        let hip =
            knee + body.thigh * (-forward * p.thigh_elevation.cos() + up * p.thigh_elevation.sin());
        let (knee, ankle) = if stride != 0.0 {
            let dir = -up * swing.cos() + forward * swing.sin();
            let knee = hip + body.thigh * dir;
            let bend = 0.25
                * stride
                * (1.0 + (phase + if k == 0 { 0.0 } else { std::f64::consts::PI }).cos());
            let shin_dir = -up * (swing - bend).cos() + forward * (swing - bend).sin();
            (knee, knee + body.shin * shin_dir)
        } else {
            (knee, ankle)
        };
        let foot = ankle + body.foot * forward - up * (ANKLE_HEIGHT * 0.6);
        hips[k] = hip;
        legs[k] = (knee, ankle, foot);
    }
    let pelvis = hips[0].lerp(hips[1], 0.5);
    let axis = up * p.lean.cos() + forward * p.lean.sin();
    let spine_shoulder = pelvis + axis * body.trunk;
    let neck = spine_shoulder + axis * (0.3 * body.neck_head);
    let head = spine_shoulder + axis * body.neck_head;
    let shoulders = [
        spine_shoulder + left * body.half_shoulders - axis * 0.03,
        spine_shoulder - left * body.half_shoulders - axis * 0.03,
    ];
    for (j, v) in [
        (Joint::SpineBase, pelvis),
        (Joint::SpineMid, pelvis + axis * (0.5 * body.trunk)),
        (Joint::SpineShoulder, spine_shoulder),
        (Joint::Neck, neck),
        (Joint::Head, head),
        (Joint::ShoulderLeft, shoulders[0]),
        (Joint::ShoulderRight, shoulders[1]),
        (Joint::HipLeft, hips[0]),
        (Joint::HipRight, hips[1]),
        (Joint::KneeLeft, legs[0].0),
        (Joint::AnkleLeft, legs[0].1),
        (Joint::FootLeft, legs[0].2),
        (Joint::KneeRight, legs[1].0),
        (Joint::AnkleRight, legs[1].1),
        (Joint::FootRight, legs[1].2),
    ] {
        s.set(j, v);
    }
    Trunk {
        pelvis,
        forward,
        left,
        axis,
        shoulders,
    }
}

/// Places one arm so that its hand joint reaches `target` (or as near as
/// the arm reaches), with the elbow below the shoulder-hand line and turned
/// outward; writes elbow, wrist, hand, hand tip and thumb. `side` is +1 for
/// the left arm, -1 for the right.
pub(crate) fn pose_arm(body: &Body, trunk: &Trunk, arm: usize, target: DVec3, s: &mut Skeleton) {
    let side = if arm == 0 { 1.0 } else { -1.0 };
    let shoulder = trunk.shoulders[arm];
    let (a, b) = (body.upper_arm, body.forearm);
    // Aim the wrist so that wrist + hand offset lands on the target; two
    // passes settle the forearm direction.
    let mut fore_dir = (target - shoulder).normalize_or(-DVec3::Z);
    let mut elbow = shoulder;
    let mut wrist = shoulder;
    for _ in 0..3 {
        let wrist_target = target - fore_dir * body.hand;
        let d = wrist_target - shoulder;
        let r = d.length().clamp(0.25 * (a + b), 0.999 * (a + b));
        let u = d.normalize_or(-DVec3::Z);
        let cos_alpha = ((a * a + r * r - b * b) / (2.0 * a * r)).clamp(-1.0, 1.0);
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).sqrt();
        // Elbow swivel: down and a little outward, perpendicular to u.
        let hint = -DVec3::Z + 0.6 * side * trunk.left - 0.2 * trunk.forward;
        let mut n = hint - u * hint.dot(u);
        if n.length() < 1e-6 {
            n = trunk.forward - u * trunk.forward.dot(u);
        }
        let n = n.normalize();
        elbow = shoulder + a * (cos_alpha * u + sin_alpha * n);
        wrist = shoulder + u * r;
        fore_dir = (wrist - elbow).normalize();
    }
    let hand = wrist + fore_dir * body.hand;
    let palm_side = DQuat::from_axis_angle(fore_dir, side * 0.5) * (trunk.left * side);
    s.set(
        if arm == 0 {
            Joint::ElbowLeft
        } else {
            Joint::ElbowRight
        },
        elbow,
    );
    s.set(
        if arm == 0 {
            Joint::WristLeft
        } else {
            Joint::WristRight
        },
        wrist,
    );
    s.set(
        if arm == 0 {
            Joint::HandLeft
        } else {
            Joint::HandRight
        },
        hand,
    );
    s.set(
        if arm == 0 {
            Joint::HandTipLeft
        } else {
            Joint::HandTipRight
        },
        hand + fore_dir * body.hand,
    );
    s.set(
        if arm == 0 {
            Joint::ThumbLeft
        } else {
            Joint::ThumbRight
        },
        hand + fore_dir * (0.3 * body.hand) - palm_side * (0.8 * body.hand),
    );
}

/// Where a relaxed hand hangs.
pub(crate) fn rest_hand(body: &Body, trunk: &Trunk, arm: usize) -> DVec3 {
    let side = if arm == 0 { 1.0 } else { -1.0 };
    let hanging = trunk.shoulders[arm]
        - DVec3::Z * (0.93 * (body.upper_arm + body.forearm + body.hand))
        + trunk.forward * 0.06
        + trunk.left * side * 0.04;
    // Seated on the floor the hands rest on it (the elbow bends).
    DVec3::new(hanging.x, hanging.y, hanging.z.max(0.06))
}
