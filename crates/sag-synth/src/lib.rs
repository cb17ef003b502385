//! # sag-synth: a synthetic two-person interaction corpus
//!
//! The paper's own RGB-D dataset (Table I) is not public, so this crate
//! generates one that exercises the same method: the five interactions
//! Shake Hands, High Five, Pull Up, Wave Hands and Hand Over, in the
//! scenarios of Sec. VIII, with the instance counts of Table I
//! (29 / 48 / 46 / 46 / 55).
//!
//! Each sequence is scripted as phases (approach, reach, the contact of the
//! category, retract) with minimum-jerk timing, between two adults of random
//! stature whose bone lengths stay exactly constant within a sequence. Legs
//! are posed by angles with the ankles fixed (standing, sitting on a chair
//! or the floor, rising), arms by two-link inverse kinematics towards hand
//! goals. The scene is placed 2.6-3.4 m in front of a virtual sensor at the
//! world origin looking along +x and corrupted like a Kinect (depth-dependent
//! correlated noise, dropped and inferred joints; [`KinectNoise`]).
//! Per-frame ground truth (the phase of each agent and of the pair) is kept
//! in [`sag_skeleton::Labels`].
//!
//! Deterministic: every sequence is seeded from `(seed, category, scenario,
//! index)` through the portable Xoshiro256++ generator, so a corpus does
//! not depend on the order or the machine it is generated on.
//!
//! Depends on: `sag-skeleton` (types), `glam`, `rand`, `rand_distr`,
//! `rand_xoshiro`. Must never depend on: grammar, robot or hardware crates;
//! learners never see its ground truth except in tests and evaluation.

mod body;
mod noise;
mod scene;

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_skeleton::{Labels, Meta, Sequence, vocabulary};
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use body::{Body, Posture};
pub use noise::{KinectNoise, corrupt};

/// Version of the generator; part of every sequence's `source`. Bump it
/// when the output for a given seed changes, and regenerate the fixtures.
pub const GENERATOR_VERSION: u32 = 1;

/// Why a sequence could not be generated.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum SynthError {
    /// The scenario does not exist for the category.
    #[error("{category} has scenarios 1 to {max}, not {scenario}")]
    NoSuchScenario {
        /// Category name.
        category: &'static str,
        /// The scenario asked for.
        scenario: u8,
        /// The last scenario of the category.
        max: u8,
    },
    /// A configuration value is unusable.
    #[error("invalid synthesis config: {0}")]
    InvalidConfig(&'static str),
}

/// The five interactions of the paper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Category {
    /// Social etiquette: shaking right hands.
    ShakeHands,
    /// Social etiquette: a high five with the right hands.
    HighFive,
    /// Helping: pulling up a person who sits on the floor or in a chair.
    PullUp,
    /// Social etiquette: waving at each other from a distance.
    WaveHands,
    /// Collaboration: agent 1 hands a cup to agent 2.
    HandOver,
}

impl Category {
    /// All five, in the order of Table I.
    pub const ALL: [Category; 5] = [
        Category::ShakeHands,
        Category::HighFive,
        Category::PullUp,
        Category::WaveHands,
        Category::HandOver,
    ];

    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Category::ShakeHands => vocabulary::SHAKE_HANDS,
            Category::HighFive => vocabulary::HIGH_FIVE,
            Category::PullUp => vocabulary::PULL_UP,
            Category::WaveHands => vocabulary::WAVE_HANDS,
            Category::HandOver => vocabulary::HAND_OVER,
        }
    }

    /// The category with this name.
    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }

    /// `(scenario, instances)` of Table I. Scenarios (Sec. VIII), for Pull
    /// Up: (1) agent 1 sits on the floor, agent 2 stands; (2) agent 1 sits in
    /// a chair, agent 2 stands; (3) agent 1 sits in a chair, agent 2
    /// approaches. For the others: (1) both stand; (2) agent 1 stands, agent
    /// 2 approaches; (3) agent 1 sits, agent 2 stands nearby; (4) agent 1
    /// sits, agent 2 approaches. Scenarios with no instances in Table I are
    /// listed with 0.
    pub fn table1(self) -> &'static [(u8, usize)] {
        match self {
            Category::ShakeHands => &[(1, 19), (2, 10), (3, 0), (4, 0)],
            Category::HighFive => &[(1, 18), (2, 7), (3, 0), (4, 23)],
            Category::PullUp => &[(1, 21), (2, 16), (3, 9)],
            Category::WaveHands => &[(1, 0), (2, 28), (3, 0), (4, 18)],
            Category::HandOver => &[(1, 34), (2, 6), (3, 8), (4, 7)],
        }
    }

    /// Whether the interaction involves an object (the cup of Hand Over).
    pub fn has_object(self) -> bool {
        self == Category::HandOver
    }
}

/// Parameters of generation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
#[non_exhaustive]
pub struct SynthConfig {
    /// Frames per second (Kinect v2: 30).
    pub fps: f64,
    /// Sensor corruption; `None` gives the clean ground-truth skeletons
    /// (still rounded to the default quantum, 1 mm).
    pub kinect: Option<KinectNoise>,
}

impl Default for SynthConfig {
    fn default() -> Self {
        SynthConfig {
            fps: 30.0,
            kinect: Some(KinectNoise::default()),
        }
    }
}

/// SplitMix64 finaliser: a well-spread 64-bit seed from a few small numbers.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of one sequence.
pub fn sequence_seed(seed: u64, category: Category, scenario: u8, index: usize) -> u64 {
    mix(mix(mix(seed ^ (category as u64 + 1) << 56) ^ u64::from(scenario) << 48) ^ index as u64)
}

/// Generates one sequence: instance `index` of `category` in `scenario`.
pub fn generate(
    category: Category,
    scenario: u8,
    index: usize,
    seed: u64,
    cfg: &SynthConfig,
) -> Result<Sequence, SynthError> {
    let max = category.table1().len() as u8;
    if scenario == 0 || scenario > max {
        return Err(SynthError::NoSuchScenario {
            category: category.name(),
            scenario,
            max,
        });
    }
    if !(cfg.fps > 0.0 && cfg.fps <= 1000.0) {
        return Err(SynthError::InvalidConfig("fps must be in (0, 1000]"));
    }
    let s = sequence_seed(seed, category, scenario, index);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(s);
    let scene = scene::Scene::new(category, scenario, &mut rng);
    let frames = (scene.duration() * cfg.fps).ceil() as usize + 1;
    let mut seq = Sequence {
        meta: Meta {
            name: format!("{}-s{scenario}-{index:03}", category.name()),
            category: category.name().to_owned(),
            source: format!(
                "sag-synth v{GENERATOR_VERSION} seed {seed} scenario {scenario} index {index}"
            ),
        },
        fps: cfg.fps,
        timestamps: Vec::with_capacity(frames),
        agent1: Vec::with_capacity(frames),
        agent2: Vec::with_capacity(frames),
        object: category.has_object().then(|| Vec::with_capacity(frames)),
        labels: Some(Labels::default()),
    };
    for f in 0..frames {
        let t = f as f64 / cfg.fps;
        let out = scene.frame(t);
        seq.timestamps.push(t);
        seq.agent1.push(out.agent1);
        seq.agent2.push(out.agent2);
        if let Some(o) = &mut seq.object {
            o.push(out.object);
        }
        if let Some(l) = &mut seq.labels {
            l.agent1.push(out.labels[0].to_owned());
            l.agent2.push(out.labels[1].to_owned());
            l.joint.push(out.labels[2].to_owned());
        }
    }
    match &cfg.kinect {
        Some(k) => {
            let mut noise_rng = Xoshiro256PlusPlus::seed_from_u64(mix(s ^ 0x4B49_4E45_4354));
            corrupt(&mut seq, k, &mut noise_rng);
        }
        None => noise::quantise(&mut seq, KinectNoise::default().quantum),
    }
    Ok(seq)
}

/// Every `(category, scenario, instances)` of Table I with instances, in order.
pub fn table1() -> Vec<(Category, u8, usize)> {
    Category::ALL
        .iter()
        .flat_map(|&c| {
            c.table1()
                .iter()
                .filter(|(_, n)| *n > 0)
                .map(move |&(s, n)| (c, s, n))
        })
        .collect()
}

/// One recording of the corpus: `(category, scenario, index)`.
pub type RecordingId = (Category, u8, usize);

/// Sec. VIII's protocol for one category: training on the first 3/4
/// (rounded) of scenario 1 (scenario 2 for Wave Hands, which has no
/// scenario 1), testing on every other recording of the category.
/// Returns `(train, test)`; the two never share a recording.
pub fn protocol_split(category: Category) -> (Vec<RecordingId>, Vec<RecordingId>) {
    let train_scenario = if category == Category::WaveHands {
        2
    } else {
        1
    };
    let mut train = Vec::new();
    let mut test = Vec::new();
    for &(scenario, n) in category.table1() {
        let cut = if scenario == train_scenario {
            (n as f64 * 0.75).round() as usize
        } else {
            0
        };
        for i in 0..n {
            if i < cut {
                train.push((category, scenario, i));
            } else {
                test.push((category, scenario, i));
            }
        }
    }
    (train, test)
}

/// The whole corpus of Table I: 224 sequences.
pub fn corpus(seed: u64, cfg: &SynthConfig) -> Result<Vec<Sequence>, SynthError> {
    let mut out = Vec::new();
    for (c, s, n) in table1() {
        for i in 0..n {
            out.push(generate(c, s, i, seed, cfg)?);
        }
    }
    Ok(out)
}

/// The small sample committed in `fixtures/synth`: instance 0 of every
/// scenario of Table I (14 sequences), seed [`SAMPLE_SEED`].
pub fn sample(cfg: &SynthConfig) -> Result<Vec<Sequence>, SynthError> {
    table1()
        .into_iter()
        .map(|(c, s, _)| generate(c, s, 0, SAMPLE_SEED, cfg))
        .collect()
}

/// Seed of the committed sample.
pub const SAMPLE_SEED: u64 = 2017;
