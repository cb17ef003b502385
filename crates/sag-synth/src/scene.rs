//! The interaction scripts: timing, layout and hand goals per category.

use std::f64::consts::{PI, TAU};

use glam::{DQuat, DVec3};
use rand::{Rng, RngExt};
use sag_skeleton::Skeleton;

use crate::Category;
use crate::body::{Body, Posture, Trunk, pose_arm, pose_trunk, rest_hand};

/// Minimum-jerk progress from 0 at `t0` to 1 at `t1`.
pub(crate) fn mj(t: f64, t0: f64, t1: f64) -> f64 {
    if t <= t0 {
        return 0.0;
    }
    if t >= t1 {
        return 1.0;
    }
    let x = (t - t0) / (t1 - t0);
    x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
}

/// How agent 1 sits or stands, and whether agent 2 walks in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Seat {
    Stand,
    Chair,
    Floor,
}

pub(crate) fn layout(category: Category, scenario: u8) -> (Seat, bool) {
    match (category, scenario) {
        (Category::PullUp, 1) => (Seat::Floor, false),
        (Category::PullUp, 2) => (Seat::Chair, false),
        (Category::PullUp, _) => (Seat::Chair, true),
        (_, 1) => (Seat::Stand, false),
        (_, 2) => (Seat::Stand, true),
        (_, 3) => (Seat::Chair, false),
        _ => (Seat::Chair, true),
    }
}

/// Phase boundaries, seconds.
#[derive(Debug, Clone, Copy)]
struct Times {
    approach: (f64, f64),
    reach1: (f64, f64),
    reach2: (f64, f64),
    main: (f64, f64),
    retract1: (f64, f64),
    retract2: (f64, f64),
    end: f64,
}

pub(crate) struct Scene {
    pub(crate) category: Category,
    seat: Seat,
    body1: Body,
    body2: Body,
    times: Times,
    /// Agent 2's feet: start and end of the approach (scene frame), and its yaw.
    start2: DVec3,
    end2: DVec3,
    /// Agent 1's feet.
    feet1: DVec3,
    /// Handedness of each agent's gesture (0 left, 1 right).
    hand1: usize,
    hand2: usize,
    /// Category-specific numbers: oscillation frequency, amplitude, heights.
    freq: f64,
    amp: f64,
    /// Placement of the scene in the world: yaw and offset.
    place_yaw: f64,
    place_at: DVec3,
}

pub(crate) struct FrameOut {
    pub(crate) agent1: Skeleton,
    pub(crate) agent2: Skeleton,
    pub(crate) object: Option<DVec3>,
    pub(crate) labels: [&'static str; 3],
}

impl Scene {
    pub(crate) fn new<R: Rng + ?Sized>(category: Category, scenario: u8, rng: &mut R) -> Scene {
        let (seat, approach) = layout(category, scenario);
        let body1 = Body::random(rng);
        let body2 = Body::random(rng);
        // Interpersonal distance, agent 2's feet from agent 1's pelvis.
        let distance = match category {
            Category::ShakeHands => rng.random_range(0.8..0.95),
            Category::HighFive => rng.random_range(0.8..1.0),
            Category::HandOver => rng.random_range(0.8..0.95),
            Category::WaveHands => rng.random_range(2.0..3.2),
            Category::PullUp if seat == Seat::Floor => rng.random_range(0.5..0.6),
            Category::PullUp => rng.random_range(0.7..0.8),
        };
        let probe = posture1(seat, DVec3::ZERO, 0.0);
        let pelvis_offset = pose_trunk(&body1, &probe, &mut Skeleton::default())
            .pelvis
            .x;
        let feet1 = DVec3::ZERO;
        // Pull Up: agent 1 ends up standing on its own feet, so agent 2 keeps
        // its distance from those, not from the seated pelvis.
        let from = if category == Category::PullUp {
            0.0
        } else {
            pelvis_offset
        };
        let end2 = DVec3::new(from + distance, rng.random_range(-0.05..0.05), 0.0);
        let walk = if approach {
            rng.random_range(2.0..3.5)
        } else {
            0.0
        };
        let side = rng.random_range(-0.6..0.6) * walk / 3.0;
        let start2 = end2 + DVec3::new(walk, side, 0.0);
        let speed = rng.random_range(0.9..1.3);
        let t_pre = rng.random_range(0.3..0.8);
        let approach_t = (
            t_pre,
            t_pre + if approach { 1.875 * walk / speed } else { 0.0 },
        );
        let reach_len = move_time(category, rng);
        let lag: f64 = rng.random_range(-0.15..0.15);
        let r0 = approach_t.1 - if approach { 0.4 } else { 0.0 } + rng.random_range(0.0..0.3);
        let reach1 = (r0 + lag.max(0.0), r0 + lag.max(0.0) + reach_len);
        let reach2 = (r0 + (-lag).max(0.0), r0 + (-lag).max(0.0) + reach_len);
        let main_start = reach1.1.max(reach2.1);
        let main_len = match category {
            Category::ShakeHands => rng.random_range(1.0..2.0),
            Category::HighFive => rng.random_range(0.15..0.3),
            Category::PullUp => rng.random_range(1.6..2.3),
            Category::WaveHands => rng.random_range(1.5..3.0),
            Category::HandOver => rng.random_range(0.4..0.8),
        };
        let main = (main_start, main_start + main_len);
        let back = move_time(category, rng);
        let lag2 = rng.random_range(0.0..0.25);
        let (retract1, retract2) = match category {
            // The giver lets go first; the taker follows.
            Category::HandOver => (
                (main.1, main.1 + back),
                (main.1 + lag2, main.1 + lag2 + back),
            ),
            _ => (
                (main.1 + lag2 * 0.5, main.1 + lag2 * 0.5 + back),
                (main.1, main.1 + back),
            ),
        };
        let end = retract1.1.max(retract2.1) + rng.random_range(0.3..0.8);
        let hand1 = if category == Category::WaveHands && rng.random::<f64>() < 0.2 {
            0
        } else {
            1
        };
        let hand2 = if category == Category::WaveHands && rng.random::<f64>() < 0.2 {
            0
        } else {
            1
        };
        let (freq, amp) = match category {
            Category::ShakeHands => (rng.random_range(2.0..3.0), rng.random_range(0.025..0.045)),
            Category::WaveHands => (rng.random_range(1.2..2.0), rng.random_range(0.06..0.10)),
            _ => (0.0, 0.0),
        };
        Scene {
            category,
            seat,
            body1,
            body2,
            times: Times {
                approach: approach_t,
                reach1,
                reach2,
                main,
                retract1,
                retract2,
                end,
            },
            start2,
            end2,
            feet1,
            hand1,
            hand2,
            freq,
            amp,
            place_yaw: rng.random_range(0.0..TAU),
            place_at: DVec3::new(rng.random_range(2.6..3.4), rng.random_range(-0.4..0.4), 0.0),
        }
    }

    pub(crate) fn duration(&self) -> f64 {
        self.times.end
    }

    /// Where the scene's middle sits in the world and how it is turned.
    fn to_world(&self, p: DVec3) -> DVec3 {
        let centre = (self.feet1 + self.end2) * 0.5;
        self.place_at + DQuat::from_rotation_z(self.place_yaw) * (p - centre)
    }

    pub(crate) fn frame(&self, t: f64) -> FrameOut {
        let tm = &self.times;
        // Agent 2's feet along the approach, minimum-jerk in time; gait from distance.
        let s = mj(t, tm.approach.0, tm.approach.1);
        let feet2 = self.start2.lerp(self.end2, s);
        let walked = (self.start2 - self.end2).length() * s;
        let speed_frac = if tm.approach.1 > tm.approach.0 {
            let x = ((t - tm.approach.0) / (tm.approach.1 - tm.approach.0)).clamp(0.0, 1.0);
            30.0 * x * x * (1.0 - x) * (1.0 - x) / 1.875
        } else {
            0.0
        };
        // Facing: towards agent 1 when still, turning continuously towards the
        // walking direction as the walk speeds up.
        let yaw2 = {
            let d = self.end2 - self.start2;
            if d.length() > 1e-6 {
                let walk_yaw = d.y.atan2(d.x);
                let off = (walk_yaw - PI + PI).rem_euclid(TAU) - PI;
                PI + off * (3.0 * speed_frac).min(1.0)
            } else {
                PI
            }
        };
        let mut p2 = Posture::standing(feet2, yaw2);
        p2.gait = (walked / 0.35 * PI, 0.3 * speed_frac);
        let mut p1 = posture1(self.seat, self.feet1, 0.0);
        // Category-specific body motion.
        let reach_s1 = mj(t, tm.reach1.0, tm.reach1.1);
        let reach_s2 = mj(t, tm.reach2.0, tm.reach2.1);
        let back1 = mj(t, tm.retract1.0, tm.retract1.1);
        let back2 = mj(t, tm.retract2.0, tm.retract2.1);
        let engaged1 = reach_s1 * (1.0 - back1);
        let engaged2 = reach_s2 * (1.0 - back2);
        match self.category {
            Category::PullUp => {
                let rise = mj(t, tm.main.0 + 0.3, tm.main.1);
                p1 = p1.blend(&Posture::standing(self.feet1, 0.0), rise);
                p1.lean += 0.35 * (rise * PI).sin();
                // The helper bends over only as far as the grasp needs: the
                // held-out hands are at about 1.0 m (floor) or 1.2 m (chair).
                let bend = if self.seat == Seat::Floor { 0.7 } else { 0.2 };
                p2.lean = bend * engaged2 * (1.0 - 0.7 * rise);
            }
            Category::ShakeHands | Category::HandOver => {
                p1.lean += 0.12 * engaged1;
                p2.lean += 0.12 * engaged2;
            }
            _ => {}
        }
        let mut a1 = Skeleton::default();
        let mut a2 = Skeleton::default();
        let t1 = pose_trunk(&self.body1, &p1, &mut a1);
        let t2 = pose_trunk(&self.body2, &p2, &mut a2);
        let rest1 = [
            rest_hand(&self.body1, &t1, 0),
            rest_hand(&self.body1, &t1, 1),
        ];
        let rest2 = [
            rest_hand(&self.body2, &t2, 0),
            rest_hand(&self.body2, &t2, 1),
        ];
        let mut goal1 = rest1;
        let mut goal2 = rest2;
        let mut cup: Option<(f64, f64)> = None;
        let lateral = DVec3::Y; // agent 1's left, in the scene frame
        let main = tm.main;
        let in_main = t >= main.0 && t < main.1;
        let labels: [&'static str; 3];
        match self.category {
            Category::ShakeHands | Category::HighFive => {
                let m = self.meeting_point(&t1, &t2);
                let wobble = if self.category == Category::ShakeHands && in_main {
                    DVec3::Z
                        * self.amp
                        * (TAU * self.freq * (t - main.0)).sin()
                        * mj(t, main.0, main.0 + 0.2)
                        * (1.0 - mj(t, main.1 - 0.2, main.1))
                } else {
                    DVec3::ZERO
                };
                // Right hands meet side by side, palms together.
                let gap = if self.category == Category::ShakeHands {
                    0.025
                } else {
                    0.02
                };
                goal1[1] = rest1[1].lerp(m + wobble - DVec3::X * gap, engaged1);
                goal2[1] = rest2[1].lerp(m + wobble + DVec3::X * gap, engaged2);
                let contact = if self.category == Category::ShakeHands {
                    "shake"
                } else {
                    "contact"
                };
                labels = self.labels_common(t, contact);
            }
            Category::PullUp => {
                let rise = mj(t, main.0 + 0.3, main.1);
                // The grasp: in front of agent 1's shoulders at first, then
                // rising with agent 1 towards agent 2.
                let sh = (t1.shoulders[0] + t1.shoulders[1]) * 0.5;
                // Agent 1 holds its arms out forward and up: higher from the floor.
                let elevation: f64 = if self.seat == Seat::Floor { 0.9 } else { 0.3 };
                let reach = 0.85 * (self.body1.upper_arm + self.body1.forearm);
                let g0 = sh + (DVec3::X * elevation.cos() + DVec3::Z * elevation.sin()) * reach;
                let g1 = DVec3::new(
                    (t1.pelvis.x + t2.pelvis.x) * 0.5,
                    0.0,
                    0.55 * self.body1.height,
                );
                let mut g = if t < main.0 { g0 } else { g0.lerp(g1, rise) };
                // Hands are held at arm's length: at least 0.3 m in front of
                // agent 1's chest, however far it leans while rising.
                let chest = t1.pelvis + t1.axis * (0.7 * self.body1.trunk);
                g.x = g.x.max(chest.x + 0.3);
                let w = 0.11;
                for (arm, sign) in [(0usize, 1.0), (1, -1.0)] {
                    goal1[arm] =
                        rest1[arm].lerp(g + lateral * sign * w - DVec3::X * 0.02, engaged1);
                    // Agent 2's right hand holds agent 1's left, and so on.
                    goal2[1 - arm] =
                        rest2[1 - arm].lerp(g + lateral * sign * w + DVec3::X * 0.02, engaged2);
                }
                let walking = t < tm.approach.1;
                labels = if t < tm.reach1.0.min(tm.reach2.0) {
                    [
                        "sit",
                        pick(walking, "approach", "stand"),
                        pick(walking, "approach", "idle"),
                    ]
                } else if t < main.0 {
                    ["reach", "reach", "reach"]
                } else if t < main.0 + 0.3 {
                    ["grasp", "grasp", "grasp"]
                } else if t < main.1 {
                    ["rise", "pull", "pull"]
                } else if t < tm.retract1.1.max(tm.retract2.1) {
                    [
                        pick(t < tm.retract1.1, "retract", "stand"),
                        pick(t < tm.retract2.1, "retract", "stand"),
                        "release",
                    ]
                } else {
                    ["stand", "stand", "idle"]
                };
            }
            Category::WaveHands => {
                let wave = |body: &Body, trunk: &Trunk, arm: usize, t0: f64, t1: f64| {
                    let side = if arm == 0 { 1.0 } else { -1.0 };
                    let up = trunk.shoulders[arm]
                        + trunk.forward * 0.12
                        + trunk.left * side * 0.2
                        + DVec3::Z * (0.8 * (body.upper_arm + body.forearm));
                    let osc = trunk.left
                        * self.amp
                        * (TAU * self.freq * (t - t0)).sin()
                        * mj(t, t0, t0 + 0.3)
                        * (1.0 - mj(t, t1 - 0.3, t1));
                    up + osc
                };
                // Agent 2 answers a little after agent 1: its reach starts later.
                goal1[self.hand1] = rest1[self.hand1].lerp(
                    wave(&self.body1, &t1, self.hand1, main.0, tm.retract1.0),
                    engaged1,
                );
                goal2[self.hand2] = rest2[self.hand2].lerp(
                    wave(&self.body2, &t2, self.hand2, main.0, tm.retract2.0),
                    engaged2,
                );
                labels = self.labels_common(t, "wave");
            }
            Category::HandOver => {
                let e = DVec3::new(
                    (t1.pelvis.x + t2.pelvis.x) * 0.5,
                    0.0,
                    0.5 * (t1.shoulders[1].z + t2.shoulders[1].z) - 0.4,
                );
                let half = 0.045;
                let transfer = 0.5 * (main.0 + main.1);
                goal1[1] = rest1[1].lerp(e - DVec3::X * half, engaged1);
                goal2[1] = rest2[1].lerp(e + DVec3::X * half, engaged2);
                labels = self.labels_common(t, "transfer");
                // The cup: in agent 1's hand until the middle of the
                // transfer, then in agent 2's (placed once the hands are posed).
                cup = Some((transfer, half));
            }
        }
        for (arm, g) in goal1.iter().enumerate() {
            pose_arm(&self.body1, &t1, arm, *g, &mut a1);
        }
        for (arm, g) in goal2.iter().enumerate() {
            pose_arm(&self.body2, &t2, arm, *g, &mut a2);
        }
        let object = cup.map(|(transfer, half)| {
            let hand = |s: &Skeleton, fallback: DVec3| {
                s.get(sag_skeleton::Joint::HandRight).unwrap_or(fallback)
            };
            if t < transfer {
                hand(&a1, goal1[1]) + DVec3::X * half
            } else {
                hand(&a2, goal2[1]) - DVec3::X * half
            }
        });
        self.finish(a1, a2, object, labels)
    }

    fn finish(
        &self,
        mut a1: Skeleton,
        mut a2: Skeleton,
        object: Option<DVec3>,
        labels: [&'static str; 3],
    ) -> FrameOut {
        for s in [&mut a1, &mut a2] {
            for j in s.joints.iter_mut() {
                j.position = self.to_world(j.position);
            }
        }
        FrameOut {
            agent1: a1,
            agent2: a2,
            object: object.map(|p| self.to_world(p)),
            labels,
        }
    }

    /// Where the right hands meet: between the two right shoulders, at a
    /// height that both reach (shake, hand over) or above (high five).
    fn meeting_point(&self, t1: &Trunk, t2: &Trunk) -> DVec3 {
        let mid = (t1.shoulders[1] + t2.shoulders[1]) * 0.5;
        let low = t1.shoulders[1].z.min(t2.shoulders[1].z);
        match self.category {
            Category::HighFive => DVec3::new(mid.x, mid.y, low + 0.35),
            _ => DVec3::new(mid.x, mid.y, low - 0.32),
        }
    }

    fn labels_common(&self, t: f64, contact: &'static str) -> [&'static str; 3] {
        let tm = &self.times;
        let idle1 = if self.seat == Seat::Stand {
            "stand"
        } else {
            "sit"
        };
        let a1 = if t < tm.reach1.0 {
            idle1
        } else if t < tm.reach1.1.max(tm.main.0) {
            "reach"
        } else if t < tm.retract1.0 {
            contact
        } else if t < tm.retract1.1 {
            "retract"
        } else {
            idle1
        };
        let a2 = if t < tm.approach.1 && tm.approach.1 > tm.approach.0 && t < tm.reach2.0 {
            "approach"
        } else if t < tm.reach2.0 {
            "stand"
        } else if t < tm.reach2.1.max(tm.main.0) {
            "reach"
        } else if t < tm.retract2.0 {
            contact
        } else if t < tm.retract2.1 {
            "retract"
        } else {
            "stand"
        };
        let joint = if t < tm.reach1.0.min(tm.reach2.0) {
            if tm.approach.1 > tm.approach.0 && t < tm.approach.1 {
                "approach"
            } else {
                "idle"
            }
        } else if t < tm.main.0 {
            "reach"
        } else if t < tm.main.1 {
            contact
        } else if t < tm.retract1.1.max(tm.retract2.1) {
            "release"
        } else {
            "idle"
        };
        [a1, a2, joint]
    }
}

fn pick(cond: bool, yes: &'static str, no: &'static str) -> &'static str {
    if cond { yes } else { no }
}

/// Duration of a reach or a retraction. Raising a hand above the head (and
/// lowering it again) travels about 1.1 m: it gets more time, so that the
/// minimum-jerk peak speed (1.875 x distance / duration) stays near 2 m/s.
fn move_time<R: Rng + ?Sized>(category: Category, rng: &mut R) -> f64 {
    match category {
        Category::WaveHands | Category::HighFive => rng.random_range(1.0..1.4),
        _ => rng.random_range(0.7..1.0),
    }
}

fn posture1(seat: Seat, feet: DVec3, yaw: f64) -> Posture {
    match seat {
        Seat::Stand => Posture::standing(feet, yaw),
        Seat::Chair => Posture::chair(feet, yaw),
        Seat::Floor => Posture::floor(feet, yaw),
    }
}
