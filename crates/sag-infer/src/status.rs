//! The robot status sampler of Sec. VII-B.

use glam::{DQuat, DVec2, DVec3};
use rand::Rng;
use sag_aog::{ActionModel, Grammar, Motion, Relation, RelationAttr, SubtaskModel, Target};
use sag_control::{Mode, desired_from_arm_angles};
use sag_kinematics::BasePose;
use sag_skeleton::grounding::AgentFrame;
use sag_skeleton::grounding::BaseFrame;

use crate::InferError;

/// Agent 1 now, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agent1 {
    /// Agent 1's base frame (pelvis on the floor, facing).
    pub base: BaseFrame,
    /// `[left, right]` hand positions.
    pub hands: [DVec3; 2],
    /// The object's centre, if one is seen.
    pub object: Option<DVec3>,
}

/// What one arm should do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmTarget {
    /// Desired joint angles `theta_hat` (s0, s1, e0, e1 sampled, wrists 0).
    pub desired: [f64; 7],
    /// Desired hand position `h_hat`, world frame: the target of an
    /// approaching or holding attribute, else sampled from the action.
    pub hand: DVec3,
    /// The hand position sampled from the action's final-hand term, in the
    /// robot's base frame (what `hand` is, placed by the new base, when no
    /// attribute gives a target).
    pub hand_local: DVec3,
    /// For a hand with a target: where the hand ends relative to it, world
    /// frame, drawn from the sub-task's final hand-distance (or
    /// hand-object) term. The controller aims at the target itself; the
    /// posterior scores the hand at `hand + offset`, the state the
    /// sub-task's relation term describes (a hand shaking another ends a
    /// few centimetres from its centre, not on it).
    pub offset: DVec3,
    /// The control mode (Sec. VII-A).
    pub mode: Mode,
}

/// A sampled robot status: where the base goes and what each arm does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotStatus {
    /// The base position relative to agent 1 (agent 1's base frame), metres.
    pub relative_position: DVec2,
    /// The facing relative to agent 1's, radians.
    pub relative_facing: f64,
    /// The same in the world.
    pub base: BasePose,
    /// `[left, right]`.
    pub arms: [ArmTarget; 2],
}

/// The sampler's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct StatusConfig {
    /// Least likelihood (density, per square metre) of the base position
    /// (the paper: 0.05).
    pub position_threshold: f64,
    /// Least likelihood (density, per radian) of the facing (the paper: 0.3).
    pub facing_threshold: f64,
    /// Draws tried before falling back on the most likely value.
    pub max_draws: usize,
    /// Whether a new robot action's final state is drawn given where the
    /// arm is, from its final and change terms together
    /// ([`draw_finals_from`]), instead of from its final terms alone, as
    /// Sec. VII-B reads (default). Drawn from the final terms alone, a
    /// static action's final state lies a draw's spread away from where
    /// the arm is, which its concentrated change terms rate tens of nats
    /// below the action the robot is in, so that it stays in that action:
    /// over twelve seeds of the synthetic test recordings the robot waved
    /// back with an arm in 158 of 300 Wave Hands runs that way and in 221
    /// drawn given the start. It is not the default: the extra waves are
    /// mostly of the left arm (the right waved in 132 against 134), no
    /// interaction's purpose changes by more than the seeds' spread (paired
    /// t within +-0.8 over twelve seeds; Hand Over's cups 259 against 263),
    /// and one seated person's cup is no longer reached (docs/evaluation.md).
    pub from_start: bool,
    /// Hand positions proposed per arm for that draw.
    pub hand_proposals: usize,
}

impl Default for StatusConfig {
    fn default() -> Self {
        StatusConfig {
            position_threshold: 0.05,
            facing_threshold: 0.3,
            max_draws: 64,
            from_start: false,
            hand_proposals: 16,
        }
    }
}

/// Samples the robot status for joint sub-task `j` and robot action `s2`
/// of `grammar`, with agent 1 at `agent1` and the previous status
/// `previous` (Sec. VII-B):
///
/// 1. The base: the previous relative position and facing are kept while
///    their likelihoods under `j`'s relation terms still reach the
///    thresholds; otherwise each is drawn from its term until it does (at
///    most `max_draws` times; then the most likely value, the term's mean).
/// 2. Each arm `l`: the desired angles drawn from `s2`'s final-angle term
///    (wrists 0) and the hand from its final-hand term, placed by the new
///    base; if `j` bundles approaching or holding between agent 2's hand `l`
///    and a target, the hand is the target (agent 1's hand or the object)
///    and the mode is hand moving; else a static limb of `s2` is static and
///    a moving one motion mimicking.
///
/// This function does not know where the arm is; [`sample_status_from`]
/// does.
pub fn sample_status<R: Rng + ?Sized>(
    grammar: &Grammar,
    j: usize,
    s2: usize,
    agent1: &Agent1,
    previous: Option<&RobotStatus>,
    cfg: &StatusConfig,
    rng: &mut R,
) -> Result<RobotStatus, InferError> {
    sample_status_from(grammar, j, s2, agent1, previous, None, cfg, rng)
}

/// [`sample_status`], with the arms' final state drawn given where the
/// robot is when `start` (its last grounded frame) is given: each arm's
/// desired angles and hand from [`draw_finals_from`] instead of from the
/// final terms alone. The inference step passes it for an action the robot
/// would begin when [`StatusConfig::from_start`] is set, so that the final
/// state is drawn once. Without `start` the draws are those of
/// [`sample_status`], number for number.
#[allow(clippy::too_many_arguments)]
pub fn sample_status_from<R: Rng + ?Sized>(
    grammar: &Grammar,
    j: usize,
    s2: usize,
    agent1: &Agent1,
    previous: Option<&RobotStatus>,
    start: Option<&AgentFrame>,
    cfg: &StatusConfig,
    rng: &mut R,
) -> Result<RobotStatus, InferError> {
    let subtask = grammar.subtasks.get(j).ok_or(InferError::NoSuchLabel {
        category: grammar.category.clone(),
        what: "joint sub-task",
        index: j,
        count: grammar.subtasks.len(),
    })?;
    let action = grammar.actions[1].get(s2).ok_or(InferError::NoSuchLabel {
        category: grammar.category.clone(),
        what: "atomic action of agent 2",
        index: s2,
        count: grammar.actions[1].len(),
    })?;
    let finite = agent1.base.origin.is_finite()
        && agent1.base.yaw.is_finite()
        && agent1.hands.iter().all(|h| h.is_finite())
        && agent1.object.is_none_or(|o| o.is_finite());
    if !finite {
        return Err(InferError::NonFinite("agent 1"));
    }
    // 1. The base.
    let position_ok = |x: DVec2| subtask.base.ln_pdf(x.to_array()) >= cfg.position_threshold.ln();
    let facing_ok = |o: f64| subtask.facing.ln_pdf(o) >= cfg.facing_threshold.ln();
    let relative_position = match previous.map(|p| p.relative_position) {
        Some(x) if x.is_finite() && position_ok(x) => x,
        _ => draw(
            || DVec2::from_array(subtask.base.sample(rng)),
            position_ok,
            DVec2::from_array(subtask.base.mean()),
            cfg.max_draws,
        ),
    };
    let relative_facing = match previous.map(|p| p.relative_facing) {
        Some(o) if o.is_finite() && facing_ok(o) => o,
        _ => draw(
            || subtask.facing.sample(rng),
            facing_ok,
            subtask.facing.mu(),
            cfg.max_draws,
        ),
    };
    let rot = DQuat::from_rotation_z(agent1.base.yaw);
    let origin = agent1.base.origin + rot * relative_position.extend(0.0);
    let base = BasePose {
        x: origin.x,
        y: origin.y,
        yaw: sag_dist::wrap_angle(agent1.base.yaw + relative_facing),
    };
    let robot_frame = BaseFrame {
        origin: DVec3::new(base.x, base.y, 0.0),
        yaw: base.yaw,
    };
    // 2. The arms.
    let mut arms = [ArmTarget {
        desired: [0.0; 7],
        hand: DVec3::ZERO,
        hand_local: DVec3::ZERO,
        offset: DVec3::ZERO,
        mode: Mode::Static,
    }; 2];
    let given = match start {
        Some(from) => Some(draw_finals_from(action, from, cfg.hand_proposals, rng)?),
        None => None,
    };
    for (l, arm) in arms.iter_mut().enumerate() {
        let limb = &action.limbs[l];
        match given {
            Some(finals) => (arm.desired, arm.hand_local) = finals[l],
            None => {
                arm.desired = desired_from_arm_angles(limb.final_angles.sample(rng));
                arm.hand_local = limb.final_hand.sample(rng);
            }
        }
        arm.hand = robot_frame.to_world(arm.hand_local);
        let attr = hand_attribute(subtask, l);
        arm.mode = match attr {
            Some(r) => {
                let to_world = DQuat::from_rotation_z(agent1.base.yaw);
                match r.target {
                    Target::Hand(h) => {
                        let h = h.min(1);
                        arm.hand = agent1.hands[h];
                        // d[h][l]: agent 2's hand l minus agent 1's hand h.
                        arm.offset = to_world * subtask.final_distance[h][l].sample(rng);
                    }
                    Target::Object => {
                        arm.hand = agent1.object.ok_or(InferError::NoObject(j))?;
                        // The object minus agent 2's hand l.
                        if let Some((fin, _)) = &subtask.object {
                            arm.offset = -(to_world * fin[l].sample(rng));
                        }
                    }
                }
                Mode::HandMoving
            }
            None if action.motion[l] == Motion::Static => Mode::Static,
            None => Mode::MotionMimicking,
        };
    }
    Ok(RobotStatus {
        relative_position,
        relative_facing,
        base,
        arms,
    })
}

/// The approaching or holding attribute of agent 2's hand `l` in a joint
/// sub-task, the one of shortest mean distance when there are several.
pub(crate) fn hand_attribute(subtask: &SubtaskModel, l: usize) -> Option<&RelationAttr> {
    subtask
        .relations
        .iter()
        .filter(|r| r.hand == l && matches!(r.relation, Relation::Approaching | Relation::Holding))
        .min_by(|a, b| a.mean_distance.total_cmp(&b.mean_distance))
}

/// Draws until `ok`, at most `tries` times; else `fallback`.
fn draw<T: Copy>(
    mut sample: impl FnMut() -> T,
    ok: impl Fn(T) -> bool,
    fallback: T,
    tries: usize,
) -> T {
    for _ in 0..tries {
        let x = sample();
        if ok(x) {
            return x;
        }
    }
    fallback
}

/// Each arm's final angles (desired, wrists 0) and final hand (robot's
/// base frame) for `action` begun at `start`, drawn given where the arm is.
/// Each angle from the product of its final-angle and angle-change von
/// Mises (one von Mises: [`sag_dist::VonMises::times_shifted`]); the hand by
/// sampling-importance-resampling: `hand_proposals` draws of the
/// final-hand term, one kept with probability proportional to the
/// hand-movement term's density at its change from `start` (as the
/// proposals grow, a draw of the product of the two). With draws of the
/// final terms alone, a static action's final state lies a draw's spread
/// away from where the arm is, a change its concentrated change terms rate
/// tens of nats below standing still, so that the robot in any action
/// stays in it. Errors for a non-finite `start`.
pub fn draw_finals_from<R: Rng + ?Sized>(
    action: &ActionModel,
    start: &AgentFrame,
    hand_proposals: usize,
    rng: &mut R,
) -> Result<[([f64; 7], DVec3); 2], InferError> {
    let finite = start.angles.iter().flatten().all(|a| a.is_finite())
        && start.hands.iter().all(|h| h.is_finite());
    if !finite {
        return Err(InferError::NonFinite("the robot's frame"));
    }
    let mut out = [([0.0; 7], DVec3::ZERO); 2];
    for (l, slot) in out.iter_mut().enumerate() {
        let limb = &action.limbs[l];
        let mut angles = [0.0; 4];
        for (k, a) in angles.iter_mut().enumerate() {
            let product = limb.final_angles.factors()[k]
                .times_shifted(&limb.angle_change.factors()[k], start.angles[l][k])
                .map_err(|_| InferError::NonFinite("the robot's frame"))?;
            *a = product.sample(rng);
        }
        let drawn: Vec<(DVec3, f64)> = (0..hand_proposals.max(1))
            .map(|_| {
                let h = limb.final_hand.sample(rng);
                (h, limb.hand_move.ln_pdf(h - start.hands[l]))
            })
            .collect();
        let hand = if drawn.len() == 1 {
            drawn[0].0
        } else {
            let top = drawn.iter().map(|d| d.1).fold(f64::NEG_INFINITY, f64::max);
            let weights: Vec<f64> = drawn
                .iter()
                .map(|d| {
                    if top.is_finite() && d.1.is_finite() {
                        (d.1 - top).exp()
                    } else {
                        0.0
                    }
                })
                .collect();
            // No proposal with a finite density: the first, as drawn.
            let k = sag_dist::Categorical::new(&weights).map_or(0, |c| c.sample(rng));
            drawn.get(k).map_or(drawn[0].0, |d| d.0)
        };
        *slot = (desired_from_arm_angles(angles), hand);
    }
    Ok(out)
}
