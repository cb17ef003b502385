//! The world around the robot: the human as capsules, and the cup.

use glam::DVec3;
use sag_hal::ArmSide;

pub use sag_hal::{human_points, human_points_or, is_valid};

/// Where the cup is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CupHolder {
    /// In the human's hand.
    Human,
    /// Taken by a robot hand, at this offset from it (world axes).
    Robot(ArmSide, DVec3),
}

/// The Hand Over cup: it stays in the human's hand unless a robot hand has
/// been within `radius` of its centre for at least `dwell` seconds (the
/// paper: 10 cm, 0.4 s), and from then on moves with that hand.
#[derive(Debug, Clone, PartialEq)]
pub struct Cup {
    /// Take-over distance, metres.
    pub radius: f64,
    /// Take-over dwell, seconds.
    pub dwell: f64,
    /// Who holds it.
    pub holder: CupHolder,
    /// Its centre, world frame.
    pub position: DVec3,
    near_since: [Option<f64>; 2],
}

impl Cup {
    /// A cup in the human's hand at `position`, with the paper's rule.
    pub fn new(position: DVec3) -> Self {
        Cup {
            radius: 0.10,
            dwell: 0.4,
            holder: CupHolder::Human,
            position,
            near_since: [None; 2],
        }
    }

    /// One step at time `t`: the human's cup position (if the human still
    /// holds it and it is seen) and the robot's hands `[left, right]` in
    /// the world. Returns the cup's position.
    pub fn update(&mut self, t: f64, human_cup: Option<DVec3>, hands: [DVec3; 2]) -> DVec3 {
        match self.holder {
            CupHolder::Robot(side, offset) => {
                self.position = hands[side.index()] + offset;
            }
            CupHolder::Human => {
                if let Some(p) = human_cup.filter(|p| p.is_finite()) {
                    self.position = p;
                }
                for side in ArmSide::BOTH {
                    let i = side.index();
                    if (hands[i] - self.position).length() < self.radius {
                        let since = *self.near_since[i].get_or_insert(t);
                        if t - since >= self.dwell {
                            self.holder = CupHolder::Robot(side, self.position - hands[i]);
                            break;
                        }
                    } else {
                        self.near_since[i] = None;
                    }
                }
            }
        }
        self.position
    }
}
