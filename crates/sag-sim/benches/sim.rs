//! Benches: one servo step and one control period of the simulator, one
//! pass of a joint command through the whole decorator stack (watchdog,
//! velocity and position limiters, collision guard with a human), the
//! in-process replay of a 10.8 s recording, and its pictures.
#![allow(missing_docs, clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use sag_hal::{
    ArmSide, Clock, CollisionGuard, Heartbeat, JointCommand, JointPositionLimiter,
    JointVelocityLimiter, LimitTable, RobotDriver, RobotGeometry, SharedHuman, SimClock, Watchdog,
};
use sag_kinematics::geometry::HumanPoints;
use sag_kinematics::{BasePose, Baxter};
use sag_sim::replay::{ReplayOptions, replay};
use sag_sim::{NEUTRAL, SimBaxter, SimConfig, render};

fn bench(c: &mut Criterion) {
    let b = Baxter::load().unwrap();
    let clock = Arc::new(SimClock::starting_at(0.0));
    let mut sim = SimBaxter::new(&b, BasePose::default(), clock.clone(), SimConfig::default());
    let mut q = NEUTRAL.to_vec();
    q[0] = 0.4;
    sim.command_joints(&JointCommand::new(
        ArmSide::Right,
        b.right.joint_names(),
        &q,
    ))
    .unwrap();
    c.bench_function("sim/servo step (5 ms)", |bench| {
        bench.iter(|| sim.advance(black_box(0.005)))
    });
    c.bench_function("sim/control period (50 ms, 10 servo steps)", |bench| {
        bench.iter(|| sim.advance(black_box(0.05)))
    });

    // The stack, as `replay` builds it, with a person 1.1 m in front.
    let limits = LimitTable::from_chains(&[&b.left, &b.right]);
    let human = SharedHuman::new();
    let p = |x: f64, y: f64, z: f64| DVec3::new(1.1 + x, -0.25 + y, z);
    human.set(Some(HumanPoints {
        pelvis: p(0.0, 0.0, 0.95),
        chest: p(0.0, 0.0, 1.4),
        head: p(0.0, 0.0, 1.65),
        shoulders: [p(0.0, -0.18, 1.4), p(0.0, 0.18, 1.4)],
        elbows: [p(-0.1, -0.2, 1.15), p(-0.1, 0.2, 1.15)],
        wrists: [p(-0.1, -0.2, 0.9), p(-0.1, 0.2, 0.9)],
        hands: [p(-0.1, -0.2, 0.82), p(-0.1, 0.2, 0.82)],
    }));
    let beat = Heartbeat::new();
    let sim = SimBaxter::new(&b, BasePose::default(), clock.clone(), SimConfig::default());
    let mut stack = Watchdog::new(
        JointVelocityLimiter::new(
            JointPositionLimiter::new(
                CollisionGuard::new(sim, RobotGeometry::baxter(&b).unwrap(), human, 0.05, 0.05),
                limits.clone(),
            ),
            limits,
            0.05,
        ),
        clock.clone(),
        beat.clone(),
        0.2,
        0.05,
    );
    let names = b.right.joint_names().to_vec();
    let mut k = 0usize;
    c.bench_function(
        "hal/decorator stack, one arm command, target safe",
        |bench| {
            bench.iter(|| {
                beat.beat(clock.now());
                k += 1;
                let mut q = NEUTRAL.to_vec();
                q[0] = 0.02 * (k % 2) as f64;
                stack
                    .command_joints(&JointCommand::new(ArmSide::Right, &names, &q))
                    .unwrap();
                let mut log = Vec::new();
                stack.drain_interventions(&mut log);
                black_box(log);
            })
        },
    );

    // The guard alone on a base goal 3 m to the side, past a person whose
    // hands the robot's pass within d_safe between the eighths of the way
    // (the case of the guard's test): the way is certified, halved where
    // in doubt, and cut by bisection.
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let side = SharedHuman::new();
    let p = |x: f64, y: f64, z: f64| DVec3::new(1.3 + x, 1.0 + y, z);
    side.set(Some(HumanPoints {
        pelvis: p(0.0, 0.0, 0.95),
        chest: p(0.0, 0.0, 1.4),
        head: p(0.0, 0.0, 1.65),
        shoulders: [p(0.0, -0.18, 1.4), p(0.0, 0.18, 1.4)],
        elbows: [p(-0.25, -0.2, 1.25), p(-0.25, 0.2, 1.25)],
        wrists: [p(-0.45, -0.2, 1.2), p(-0.45, 0.2, 1.2)],
        hands: [p(-0.52, -0.2, 1.2), p(-0.52, 0.2, 1.2)],
    }));
    let mut dummy = sag_hal::DummyDriver::new(b.left.joint_names(), b.right.joint_names());
    dummy.state.arms[0].position = NEUTRAL.to_vec();
    dummy.state.arms[1].position = NEUTRAL.to_vec();
    let mut guard = CollisionGuard::new(dummy, geometry, side, 0.05, 0.05);
    let goal = sag_hal::BaseCommand::Goal(BasePose {
        x: 0.0,
        y: 3.0,
        yaw: 0.0,
    });
    c.bench_function(
        "hal/collision guard, base goal brushing past the person (cut)",
        |bench| {
            bench.iter(|| {
                guard.command_base(black_box(&goal)).unwrap();
                guard.inner.base_commands.clear();
                let mut log = Vec::new();
                guard.drain_interventions(&mut log);
                black_box(log);
            })
        },
    );

    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let seq = sag_skeleton::read_any(&root.join("synth/wave-hands-s2-000.sagseq")).unwrap();
    let dir = std::env::temp_dir().join(format!("sag-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut g = c.benchmark_group("replay");
    g.sample_size(10);
    g.bench_function(
        "replay of a 10.8 s recording (recording written)",
        |bench| bench.iter(|| replay(&seq, &ReplayOptions::default(), &dir).unwrap()),
    );
    let run = replay(&seq, &ReplayOptions::default(), &dir).unwrap();
    g.bench_function("GIF of the 10.8 s run (109 frames)", |bench| {
        bench.iter(|| render::animation(&b, &run.steps, 2, 10.0, &dir.join("run.gif")).unwrap())
    });
    g.bench_function("SVG still of the 10.8 s run", |bench| {
        bench.iter(|| render::still(&b, &run.steps).unwrap())
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench);
criterion_main!(benches);
