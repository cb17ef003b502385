//! Benches: one whole decision of Alg. 1 (every compatible pair sampled
//! and scored, eq. 13 solved for both arms of the pair executed) for each
//! interaction, at 40 % of a held-out recording, the robot where the
//! recorded agent 2 is; one frame of agent 1's recogniser; and one frame
//! of the interaction recogniser over the five grammars and a background,
//! without and with a descriptor.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use sag_control::{ClarabelSqp, desired_from_arm_angles};
use sag_hal::{RobotGeometry, human_points};
use sag_infer::{
    Inference, InferenceConfig, InteractionConfig, InteractionRecognizer, Observation, RobotNow,
};
use sag_kinematics::{BasePose, Baxter};
use sag_learn::{LearnConfig, Silent, learn};
use sag_skeleton::clean::{CleanConfig, clean};
use sag_skeleton::grounding::{AgentFrame, GroundingConfig, OnlineGrounder, ground};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

fn bench(c: &mut Criterion) {
    let b = Baxter::load().unwrap();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let mut grammars = Vec::new();
    let mut frame = None;
    for cat in Category::ALL {
        let (train, test) = protocol_split(cat);
        let seqs: Vec<_> = train
            .iter()
            .map(|&(c, s, i)| generate(c, s, i, 2017, &SynthConfig::default()).unwrap())
            .collect();
        let grammar = learn(cat.name(), &seqs, &LearnConfig::default(), &Silent)
            .unwrap()
            .grammar;
        grammars.push(grammar.clone());
        let (c2, s, i) = test[0];
        let mut seq = generate(c2, s, i, 2017, &SynthConfig::default()).unwrap();
        clean(&mut seq, &CleanConfig::default()).unwrap();
        let batch = ground(&seq, &GroundingConfig::default()).unwrap();
        let k = seq.len() * 2 / 5;
        let mut grounder = OnlineGrounder::new(1, GroundingConfig::default());
        let a1: Vec<AgentFrame> = (0..=k)
            .map(|f| grounder.push(seq.timestamps[f], &seq.agent1[f]).unwrap())
            .collect();
        let mut inference = Inference::new(
            grammar.clone(),
            geometry.clone(),
            ClarabelSqp::default(),
            InferenceConfig::default(),
        )
        .unwrap();
        let t = &seq.timestamps;
        let object = |f: usize| seq.object.as_ref().and_then(|o| o[f]);
        inference.initialise(
            [t[0], t[1]],
            [a1[0], a1[1]],
            [batch.agent2[0], batch.agent2[1]],
            [object(0), object(1)],
        );
        for f in 2..=k {
            inference.observe(t[f], a1[f]);
        }
        let a2 = batch.agent2[k];
        let q = [0, 1].map(|i| desired_from_arm_angles(a2.angles[i]).to_vec());
        let robot = RobotNow {
            base: BasePose {
                x: a2.base.origin.x,
                y: a2.base.origin.y,
                yaw: a2.base.yaw,
            },
            measured: q.clone(),
            commanded: q,
        };
        let obs = Observation {
            t: t[k],
            agent1: a1[k],
            object: object(k),
            body: human_points(&seq.agent1[k]),
        };
        let rng = Xoshiro256PlusPlus::seed_from_u64(2017);
        c.bench_function(&format!("decision {}", cat.name()), |bch| {
            bch.iter_batched(
                || (inference.clone(), rng.clone()),
                |(mut inf, mut r)| black_box(inf.step(&obs, &robot, &mut r).unwrap()),
                BatchSize::SmallInput,
            )
        });
        // The arm 0.05 rad behind its targets in every joint, as a moving
        // arm lags its servo: eq. 13 then also checks the line from there.
        let lagging = RobotNow {
            measured: robot
                .commanded
                .clone()
                .map(|q| q.iter().map(|x| x - 0.05).collect()),
            ..robot.clone()
        };
        c.bench_function(&format!("decision {}, arm lagging", cat.name()), |bch| {
            bch.iter_batched(
                || (inference.clone(), rng.clone()),
                |(mut inf, mut r)| black_box(inf.step(&obs, &lagging, &mut r).unwrap()),
                BatchSize::SmallInput,
            )
        });
        if cat == Category::ShakeHands {
            frame = Some((seq.clone(), k));
            let rec = inference.recognizer().clone();
            c.bench_function("recogniser frame shake-hands", |bch| {
                bch.iter_batched(
                    || rec.clone(),
                    |mut r| black_box(r.push(&grammar, t[k + 1], a1[k])),
                    BatchSize::SmallInput,
                )
            });
        }
    }

    // The interaction recogniser: five grammars and a background (here the
    // first grammar again under another name: its cost is what counts),
    // both agents, at 40 % of a Shake Hands recording.
    let (seq, k) = frame.unwrap();
    let mut background = grammars[0].clone();
    background.category = sag_infer::NONE.to_owned();
    let mut rec =
        InteractionRecognizer::new(grammars, Some(background), &InteractionConfig::default())
            .unwrap();
    for f in 0..k {
        rec.push(seq.timestamps[f], &seq.agent1[f], seq.agent2.get(f))
            .unwrap();
    }
    let f = k;
    let mut frame_of = |name: &str, rec: &InteractionRecognizer| {
        c.bench_function(name, |bch| {
            bch.iter_batched(
                || rec.clone(),
                |mut r| {
                    black_box(
                        r.push(seq.timestamps[f], &seq.agent1[f], seq.agent2.get(f))
                            .map(|b| b.best)
                            .unwrap(),
                    )
                },
                BatchSize::SmallInput,
            )
        });
    };
    frame_of("interaction recogniser frame, 5 grammars + none", &rec);

    // The same with a descriptor of the five interactions (fitted on one
    // recording of each, scenario 1: its cost does not depend on what it
    // learned), the recogniser rebuilt and fed the same frames.
    let seqs: Vec<sag_skeleton::Sequence> = Category::ALL
        .iter()
        .map(|&c| {
            let s = if c == Category::WaveHands { 2 } else { 1 };
            let mut q = generate(c, s, 0, 2017, &SynthConfig::default()).unwrap();
            clean(&mut q, &CleanConfig::default()).unwrap();
            q
        })
        .collect();
    let refs: Vec<&sag_skeleton::Sequence> = seqs.iter().collect();
    let d = sag_infer::Descriptor::fit(
        &refs,
        &GroundingConfig::default(),
        sag_infer::descriptor::DEFAULT_L2,
    )
    .unwrap();
    let mut rec = rec.with_descriptor(d).unwrap();
    for f in 0..k {
        rec.push(seq.timestamps[f], &seq.agent1[f], seq.agent2.get(f))
            .unwrap();
    }
    frame_of(
        "interaction recogniser frame, 5 grammars + none + descriptor",
        &rec,
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
