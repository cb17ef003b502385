//! # sag-kinematics: robot arm models from URDF
//!
//! Serial chains read from URDF with `urdf-rs` (Baxter's model ships in
//! `robots/baxter/` with its BSD licence and is embedded, so
//! [`Baxter::load`] works from any dependent crate; any other URDF loads with
//! [`Robot::from_urdf_file`]). A [`Chain`] runs from a base link to a tip
//! link through fixed and revolute joints, with joint position and velocity
//! limits from the URDF; it computes the pose of every link frame, the tip
//! position and the position Jacobian, in f64 with glam. A planar
//! [`BasePose`] (the mobility base under Baxter's torso) places the robot in
//! the world frame. [`collision`] reads a robot's collision model (capsules
//! anchored in link frames), places an arm's capsules and bounds how far
//! a joint motion moves them; [`way`] certifies from that bound that a
//! path keeps every pair of capsules at its floor everywhere; [`geometry`]
//! gives the capsules of a human body, exact capsule distances, and the
//! self-collision pairs the SRDF leaves to check.
//!
//! Conventions: URDF origins are parent-to-child, `xyz` in metres and `rpy`
//! fixed-axis roll-pitch-yaw (`R = Rz(yaw) Ry(pitch) Rx(roll)`); revolute
//! joints rotate about their `axis` in the child frame.
//!
//! Depends on: `glam`, `urdf-rs`, `parry3d-f64` (segment closest points),
//! `quick-xml` (the SRDF), `serde` and `serde_json` (the collision file),
//! `thiserror`. Must never depend on: the
//! grammar crates or skeleton datasets; a human body enters the robot side
//! only as geometry.

pub mod area;
pub mod collision;
pub mod geometry;
pub mod way;

pub use collision::{ArmCapsules, CollisionModel};
use geometry::Capsule;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DQuat, DVec3};
use thiserror::Error;

/// Errors of this crate.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum KinematicsError {
    /// The URDF file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's word.
        source: std::io::Error,
    },
    /// The URDF is not valid.
    #[error("{origin}: invalid URDF: {message}")]
    Urdf {
        /// File or `<string>`.
        origin: String,
        /// What urdf-rs said.
        message: String,
    },
    /// A link named in a request is not in the model.
    #[error("no link named {0:?} in the model")]
    UnknownLink(String),
    /// A joint named in a request is not in the model.
    #[error("no joint named {0:?} in the model")]
    UnknownJoint(String),
    /// The tip link cannot be reached from the base link.
    #[error("link {tip:?} is not below link {base:?}: the chain is broken")]
    BrokenChain {
        /// Base link.
        base: String,
        /// Tip link.
        tip: String,
    },
    /// A joint of a kind the chain cannot move.
    #[error(
        "joint {name:?} is {kind}, but only revolute, continuous and fixed joints are supported in a chain"
    )]
    Unsupported {
        /// Joint name.
        name: String,
        /// Its type.
        kind: String,
    },
    /// A joint vector of the wrong length.
    #[error("expected {expected} joint values, got {got}")]
    WrongJointCount {
        /// Degrees of freedom of the chain.
        expected: usize,
        /// Length given.
        got: usize,
    },
    /// A joint vector with a NaN or infinite value.
    #[error("joint value {index} is not finite")]
    NonFiniteJoint {
        /// Its index in the vector.
        index: usize,
    },
    /// A collision model that cannot be read or does not fit the robot.
    #[error("{origin}: {message}")]
    Collision {
        /// File, or what was being resolved.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// The SRDF is not valid XML, or a `<disable_collisions>` lacks a link.
    #[error("{origin}:{line}: invalid SRDF: {message}")]
    Srdf {
        /// File or `<string>`.
        origin: String,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A moving joint whose URDF `<limit>` is missing or unusable: lower
    /// above upper, a non-finite bound, or a velocity that is not positive.
    #[error("{origin}: joint {joint:?}: {message}")]
    BadLimits {
        /// File or `<string>`.
        origin: String,
        /// The joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
}

/// A rigid transform: rotation then translation (`p -> rotation * p + translation`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation.
    pub rotation: DQuat,
    /// Translation, metres.
    pub translation: DVec3,
}

impl Pose {
    /// The identity.
    pub const IDENTITY: Pose = Pose {
        rotation: DQuat::IDENTITY,
        translation: DVec3::ZERO,
    };

    /// Composition: `self` then `other` in `self`'s frame.
    pub fn mul(&self, other: &Pose) -> Pose {
        Pose {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// A point of this frame in the parent frame.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// The inverse transform: `p.inverse().apply(p.apply(x)) == x`.
    pub fn inverse(&self) -> Pose {
        let rotation = self.rotation.inverse();
        Pose {
            rotation,
            translation: -(rotation * self.translation),
        }
    }

    /// The pose of a URDF `origin` (xyz, fixed-axis rpy).
    pub fn from_urdf(xyz: [f64; 3], rpy: [f64; 3]) -> Pose {
        let r = DQuat::from_rotation_z(rpy[2])
            * DQuat::from_rotation_y(rpy[1])
            * DQuat::from_rotation_x(rpy[0]);
        Pose {
            rotation: r,
            translation: DVec3::from_array(xyz),
        }
    }
}

/// Refuses a moving joint without usable limits. urdf-rs reads a missing
/// `<limit>` as all zeros, which would silently freeze the joint at 0.
fn check_limits(j: &UrdfJoint, origin: &str) -> Result<(), KinematicsError> {
    use urdf_rs::JointType as T;
    let bad = |message: String| {
        Err(KinematicsError::BadLimits {
            origin: origin.to_owned(),
            joint: j.name.clone(),
            message,
        })
    };
    let l = &j.limits;
    match j.kind {
        T::Fixed | T::Floating | T::Planar | T::Spherical => return Ok(()),
        T::Revolute | T::Prismatic => {
            if l.lower.is_nan()
                || l.upper.is_nan()
                || l.lower.is_infinite()
                || l.upper.is_infinite()
            {
                return bad(format!("limits [{}, {}] must be finite", l.lower, l.upper));
            }
            if l.lower > l.upper {
                return bad(format!(
                    "lower limit {} is above upper limit {}",
                    l.lower, l.upper
                ));
            }
            if l.lower == 0.0 && l.upper == 0.0 && l.velocity == 0.0 {
                return bad("has no <limit> (lower, upper and velocity are all 0)".into());
            }
        }
        T::Continuous => {}
    }
    if !(l.velocity > 0.0) || !l.velocity.is_finite() {
        return bad(format!(
            "velocity limit {} must be positive and finite",
            l.velocity
        ));
    }
    Ok(())
}

/// Position and velocity limits of a joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest position, radians (`-inf` for a continuous joint).
    pub lower: f64,
    /// Highest position, radians (`+inf` for a continuous joint).
    pub upper: f64,
    /// Largest speed, rad/s.
    pub velocity: f64,
}

#[derive(Debug, Clone)]
struct UrdfJoint {
    name: String,
    parent: String,
    child: String,
    origin: Pose,
    axis: DVec3,
    kind: urdf_rs::JointType,
    limits: JointLimits,
}

/// A robot model: its joints and links, from URDF.
#[derive(Debug, Clone)]
pub struct Robot {
    /// The robot's name.
    pub name: String,
    joints: Vec<UrdfJoint>,
    /// child link -> index of the joint that carries it.
    parent_joint: HashMap<String, usize>,
    links: Vec<String>,
}

impl Robot {
    /// Loads a URDF file.
    pub fn from_urdf_file(path: &Path) -> Result<Robot, KinematicsError> {
        let text = std::fs::read_to_string(path).map_err(|e| KinematicsError::Io {
            path: path.to_path_buf(),
            source: e,
        })?;
        Robot::from_urdf_str(&text, &path.display().to_string())
    }

    /// Parses URDF text; `origin` names it in errors.
    pub fn from_urdf_str(text: &str, origin: &str) -> Result<Robot, KinematicsError> {
        let r = urdf_rs::read_from_string(text).map_err(|e| KinematicsError::Urdf {
            origin: origin.to_owned(),
            message: e.to_string(),
        })?;
        let joints: Vec<UrdfJoint> = r
            .joints
            .iter()
            .map(|j| {
                let continuous = matches!(j.joint_type, urdf_rs::JointType::Continuous);
                UrdfJoint {
                    name: j.name.clone(),
                    parent: j.parent.link.clone(),
                    child: j.child.link.clone(),
                    origin: Pose::from_urdf(j.origin.xyz.0, j.origin.rpy.0),
                    axis: DVec3::from_array(j.axis.xyz.0).normalize_or(DVec3::X),
                    kind: j.joint_type.clone(),
                    limits: JointLimits {
                        lower: if continuous {
                            f64::NEG_INFINITY
                        } else {
                            j.limit.lower
                        },
                        upper: if continuous {
                            f64::INFINITY
                        } else {
                            j.limit.upper
                        },
                        velocity: j.limit.velocity,
                    },
                }
            })
            .collect();
        for j in &joints {
            check_limits(j, origin)?;
        }
        let parent_joint = joints
            .iter()
            .enumerate()
            .map(|(i, j)| (j.child.clone(), i))
            .collect();
        Ok(Robot {
            name: r.name,
            joints,
            parent_joint,
            links: r.links.iter().map(|l| l.name.clone()).collect(),
        })
    }

    /// Names of all links.
    pub fn links(&self) -> &[String] {
        &self.links
    }

    /// The limits of a joint by name.
    pub fn joint_limits(&self, name: &str) -> Result<JointLimits, KinematicsError> {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| j.limits)
            .ok_or_else(|| KinematicsError::UnknownJoint(name.to_owned()))
    }

    /// The serial chain from `base` down to `tip`.
    pub fn chain(&self, base: &str, tip: &str) -> Result<Chain, KinematicsError> {
        for l in [base, tip] {
            if !self.links.iter().any(|x| x == l) {
                return Err(KinematicsError::UnknownLink(l.to_owned()));
            }
        }
        let mut path = Vec::new();
        let mut link = tip.to_owned();
        while link != base {
            let Some(&j) = self.parent_joint.get(&link) else {
                return Err(KinematicsError::BrokenChain {
                    base: base.to_owned(),
                    tip: tip.to_owned(),
                });
            };
            path.push(j);
            link = self.joints[j].parent.clone();
            if path.len() > self.joints.len() {
                return Err(KinematicsError::BrokenChain {
                    base: base.to_owned(),
                    tip: tip.to_owned(),
                });
            }
        }
        path.reverse();
        let mut steps = Vec::with_capacity(path.len());
        let mut pending = Pose::IDENTITY;
        let mut names = Vec::new();
        let mut limits = Vec::new();
        let mut links = Vec::new();
        let mut fixed_links = Vec::new();
        for &j in &path {
            let uj = &self.joints[j];
            let origin = pending.mul(&uj.origin);
            match uj.kind {
                urdf_rs::JointType::Fixed => {
                    fixed_links.push(FixedLink {
                        after: steps.len(),
                        link: uj.child.clone(),
                        offset: origin,
                    });
                    pending = origin;
                    continue;
                }
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {}
                ref other => {
                    return Err(KinematicsError::Unsupported {
                        name: uj.name.clone(),
                        kind: format!("{other:?}").to_lowercase(),
                    });
                }
            }
            steps.push(Step {
                origin,
                axis: uj.axis,
            });
            names.push(uj.name.clone());
            limits.push(uj.limits);
            links.push(uj.child.clone());
            pending = Pose::IDENTITY;
        }
        Ok(Chain {
            base: base.to_owned(),
            tip: tip.to_owned(),
            steps,
            tip_offset: pending,
            joint_names: names,
            limits,
            links,
            fixed_links,
        })
    }
}

/// A link carried by a fixed joint: its pose relative to the frame of the
/// last moving joint before it (`after` moving joints from the base; 0: the base).
#[derive(Debug, Clone)]
struct FixedLink {
    after: usize,
    link: String,
    offset: Pose,
}

#[derive(Debug, Clone, Copy)]
struct Step {
    /// From the previous moving frame (or the base) to this joint's frame at zero.
    origin: Pose,
    axis: DVec3,
}

/// A serial chain of revolute joints from a base link to a tip link (fixed
/// joints folded into the neighbouring transforms).
#[derive(Debug, Clone)]
pub struct Chain {
    /// Base link.
    pub base: String,
    /// Tip link.
    pub tip: String,
    steps: Vec<Step>,
    tip_offset: Pose,
    joint_names: Vec<String>,
    limits: Vec<JointLimits>,
    links: Vec<String>,
    fixed_links: Vec<FixedLink>,
}

impl Chain {
    /// Degrees of freedom.
    pub fn dof(&self) -> usize {
        self.steps.len()
    }

    /// The moving joints, base to tip.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Their limits.
    pub fn limits(&self) -> &[JointLimits] {
        &self.limits
    }

    /// The link each joint moves, base to tip.
    pub fn links(&self) -> &[String] {
        &self.links
    }

    fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        if q.len() != self.dof() {
            return Err(KinematicsError::WrongJointCount {
                expected: self.dof(),
                got: q.len(),
            });
        }
        if let Some(index) = q.iter().position(|x| !x.is_finite()) {
            return Err(KinematicsError::NonFiniteJoint { index });
        }
        Ok(())
    }

    /// The pose (in the base frame) of each joint's frame, then of the tip;
    /// `frames.len() == dof + 1`. Writes into `frames` to avoid allocating.
    pub fn forward_into(&self, q: &[f64], frames: &mut Vec<Pose>) -> Result<(), KinematicsError> {
        self.check(q)?;
        frames.clear();
        let mut t = Pose::IDENTITY;
        for (step, &qi) in self.steps.iter().zip(q) {
            t = t.mul(&step.origin);
            t.rotation *= DQuat::from_axis_angle(step.axis, qi);
            frames.push(t);
        }
        frames.push(t.mul(&self.tip_offset));
        Ok(())
    }

    /// Every joint frame and the tip, in the base frame.
    pub fn forward(&self, q: &[f64]) -> Result<Vec<Pose>, KinematicsError> {
        let mut v = Vec::with_capacity(self.dof() + 1);
        self.forward_into(q, &mut v)?;
        Ok(v)
    }

    /// The pose of every link of the chain in the base frame, base to tip:
    /// the base link, the links of moving joints and the links carried by
    /// fixed joints (arm mounts, hand, gripper), by name.
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<(String, Pose)>, KinematicsError> {
        let mut poses = Vec::new();
        self.link_poses_into(q, &mut poses)?;
        Ok(self
            .link_frames()
            .into_iter()
            .map(|(name, _)| name)
            .zip(poses)
            .collect())
    }

    /// The links of [`Chain::link_poses`], in the same order, each with the
    /// last moving joint that moves it (`None` for links fixed to the base).
    pub fn link_frames(&self) -> Vec<(String, Option<usize>)> {
        let mut out = vec![(self.base.clone(), None)];
        let mut fixed = self.fixed_links.iter().peekable();
        for k in 0..=self.dof() {
            while let Some(f) = fixed.next_if(|f| f.after == k) {
                out.push((f.link.clone(), k.checked_sub(1)));
            }
            if k < self.dof() {
                out.push((self.links[k].clone(), Some(k)));
            }
        }
        out
    }

    /// The poses of [`Chain::link_poses`] without their names, written into
    /// `out` (no allocation once it has grown): for control loops.
    pub fn link_poses_into(&self, q: &[f64], out: &mut Vec<Pose>) -> Result<(), KinematicsError> {
        self.check(q)?;
        out.clear();
        out.push(Pose::IDENTITY);
        let mut fixed = self.fixed_links.iter().peekable();
        let mut t = Pose::IDENTITY;
        for k in 0..=self.dof() {
            while let Some(f) = fixed.next_if(|f| f.after == k) {
                out.push(t.mul(&f.offset));
            }
            if let (Some(step), Some(&qk)) = (self.steps.get(k), q.get(k)) {
                t = t.mul(&step.origin);
                t.rotation *= DQuat::from_axis_angle(step.axis, qk);
                out.push(t);
            }
        }
        Ok(())
    }

    /// The tip position in the base frame.
    pub fn tip_position(&self, q: &[f64]) -> Result<DVec3, KinematicsError> {
        self.check(q)?;
        let mut t = Pose::IDENTITY;
        for (step, &qi) in self.steps.iter().zip(q) {
            t = t.mul(&step.origin);
            t.rotation *= DQuat::from_axis_angle(step.axis, qi);
        }
        Ok(t.apply(self.tip_offset.translation))
    }

    /// The tip position and the position Jacobian (`jacobian[i]` is the
    /// tip's velocity per unit speed of joint `i`: `axis_i x (p - o_i)`),
    /// written into `jacobian` (resized to `dof`).
    ///
    /// ```
    /// let baxter = sag_kinematics::Baxter::load()?;
    /// let q = [0.2, -0.5, 0.1, 1.2, 0.0, 0.9, 0.0];
    /// let mut jacobian = Vec::new();
    /// let tip = baxter.right.tip_and_jacobian(&q, &mut jacobian)?;
    /// assert_eq!(tip, baxter.right.tip_position(&q)?);
    /// // Column 0: the tip's velocity per unit speed of s0.
    /// let mut q2 = q;
    /// q2[0] += 1e-6;
    /// let moved = (baxter.right.tip_position(&q2)? - tip) / 1e-6;
    /// assert!((moved - jacobian[0]).length() < 1e-5);
    /// # Ok::<(), sag_kinematics::KinematicsError>(())
    /// ```
    pub fn tip_and_jacobian(
        &self,
        q: &[f64],
        jacobian: &mut Vec<DVec3>,
    ) -> Result<DVec3, KinematicsError> {
        self.check(q)?;
        jacobian.clear();
        let mut t = Pose::IDENTITY;
        let mut axes = [(DVec3::ZERO, DVec3::ZERO); 16];
        let many = self.dof() > axes.len();
        let mut spill = Vec::new();
        for (i, (step, &qi)) in self.steps.iter().zip(q).enumerate() {
            t = t.mul(&step.origin);
            let axis = t.rotation * step.axis;
            if many {
                spill.push((axis, t.translation));
            } else {
                axes[i] = (axis, t.translation);
            }
            t.rotation *= DQuat::from_axis_angle(step.axis, qi);
        }
        let tip = t.apply(self.tip_offset.translation);
        let list: &[(DVec3, DVec3)] = if many { &spill } else { &axes[..self.dof()] };
        jacobian.extend(list.iter().map(|(a, o)| a.cross(tip - *o)));
        Ok(tip)
    }

    /// Each moving joint's axis and origin in the base frame (base to tip),
    /// written into `out`: the columns of any point Jacobian on the chain.
    pub fn axes_into(
        &self,
        q: &[f64],
        out: &mut Vec<(DVec3, DVec3)>,
    ) -> Result<(), KinematicsError> {
        self.check(q)?;
        out.clear();
        let mut t = Pose::IDENTITY;
        for (step, &qi) in self.steps.iter().zip(q) {
            t = t.mul(&step.origin);
            out.push((t.rotation * step.axis, t.translation));
            t.rotation *= DQuat::from_axis_angle(step.axis, qi);
        }
        Ok(())
    }

    /// Clamps a joint vector into the position limits.
    pub fn clamp(&self, q: &mut [f64]) {
        for (x, l) in q.iter_mut().zip(&self.limits) {
            *x = x.clamp(l.lower, l.upper);
        }
    }
}

/// The planar pose of a mobile base in the world: position on the floor and
/// heading.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct BasePose {
    /// World x, metres.
    pub x: f64,
    /// World y, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from world +x.
    pub yaw: f64,
}

impl BasePose {
    /// The base frame in the world; `height` lifts it above the floor.
    pub fn to_pose(&self, height: f64) -> Pose {
        Pose {
            rotation: DQuat::from_rotation_z(self.yaw),
            translation: DVec3::new(self.x, self.y, height),
        }
    }
}

impl Chain {
    /// Every joint frame and the tip in the world, for a chain whose base
    /// link sits `height` above the floor on a mobile base at `base`.
    pub fn forward_world(
        &self,
        q: &[f64],
        base: &BasePose,
        height: f64,
    ) -> Result<Vec<Pose>, KinematicsError> {
        let world = base.to_pose(height);
        Ok(self.forward(q)?.iter().map(|f| world.mul(f)).collect())
    }

    /// The tip position in the world (see [`Chain::forward_world`]).
    pub fn tip_position_world(
        &self,
        q: &[f64],
        base: &BasePose,
        height: f64,
    ) -> Result<DVec3, KinematicsError> {
        Ok(base.to_pose(height).apply(self.tip_position(q)?))
    }
}

/// The embedded Baxter URDF (Rethink Robotics, BSD; see `robots/baxter/LICENSE`).
pub const BAXTER_URDF: &str = include_str!("../robots/baxter/baxter.urdf");

/// Baxter's two 7-DOF arms, `base` to `left_hand` and `right_hand`, with
/// its collision model.
#[derive(Debug, Clone)]
pub struct Baxter {
    /// The whole model.
    pub robot: Robot,
    /// Left arm: s0, s1, e0, e1, w0, w1, w2.
    pub left: Chain,
    /// Right arm.
    pub right: Chain,
    /// Capsules of the body and both arms ([`CollisionModel::baxter`]).
    pub collision: CollisionModel,
    /// The left arm's capsules, resolved against `left`.
    pub left_capsules: ArmCapsules,
    /// The right arm's capsules, resolved against `right`.
    pub right_capsules: ArmCapsules,
}

impl Baxter {
    /// Height of Baxter's `base` frame above the floor: an estimate for the
    /// standard pedestal (the URDF does not say); measure yours and pass it
    /// to [`Chain::forward_world`].
    pub const BASE_HEIGHT: f64 = 0.93;

    /// Loads the embedded model.
    pub fn load() -> Result<Baxter, KinematicsError> {
        Baxter::from_robot(Robot::from_urdf_str(BAXTER_URDF, "baxter.urdf (embedded)")?)
    }

    /// The arms of a Baxter model loaded elsewhere, with the embedded
    /// collision model.
    pub fn from_robot(robot: Robot) -> Result<Baxter, KinematicsError> {
        let left = robot.chain("base", "left_hand")?;
        let right = robot.chain("base", "right_hand")?;
        let collision = CollisionModel::baxter()?;
        let left_capsules = collision.arm(&left)?;
        let right_capsules = collision.arm(&right)?;
        Ok(Baxter {
            robot,
            left,
            right,
            collision,
            left_capsules,
            right_capsules,
        })
    }

    /// Every capsule of the robot for the given arm configurations, in the
    /// base frame: torso, head and pedestal, then per arm (left, right) the
    /// upper shoulder, upper arm, forearm and hand.
    pub fn capsules(&self, left: &[f64], right: &[f64]) -> Result<Vec<Capsule>, KinematicsError> {
        self.collision
            .capsules(&[(&self.left, left), (&self.right, right)])
    }
}
