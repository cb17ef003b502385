//! The evaluation's measures on hand-built cases, Sec. VIII's split, the
//! purposes read off the recordings, and every method run for real: within
//! the joint limits, reproducible.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::f64::consts::PI;

use sag_eval::metric::ArmAngles;
use sag_eval::{
    Purpose, Split, default_methods, evaluate, mean_joint_angle_difference, mean_squared_jerk,
    purpose, synthetic_split,
};
use sag_kinematics::Baxter;
use sag_synth::{Category, SynthConfig, generate, protocol_split};

fn constant(a: f64, n: usize) -> Vec<ArmAngles> {
    vec![[[a; 4]; 2]; n]
}

#[test]
fn identical_motion_differs_by_nothing_and_an_offset_by_itself() {
    let q: Vec<ArmAngles> = (0..30)
        .map(|k| {
            let x = 0.1 * k as f64;
            [[x, -x, 0.5 * x, 1.0], [x.sin(), x.cos(), 0.0, -x]]
        })
        .collect();
    assert_eq!(mean_joint_angle_difference(&q, &q), Some(0.0));
    // One angle of eight off by 0.4 rad at every step: 0.05 on average.
    let mut off = q.clone();
    for s in &mut off {
        s[1][2] += 0.4;
    }
    let d = mean_joint_angle_difference(&off, &q).unwrap();
    assert!((d - 0.05).abs() < 1e-12, "{d}");
    // Every angle off by 0.3: 0.3.
    let all: Vec<ArmAngles> = q.iter().map(|s| s.map(|a| a.map(|x| x - 0.3))).collect();
    let d = mean_joint_angle_difference(&all, &q).unwrap();
    assert!((d - 0.3).abs() < 1e-12, "{d}");
    // Nothing to compare.
    assert_eq!(mean_joint_angle_difference(&[], &[]), None);
    assert_eq!(mean_joint_angle_difference(&q[..3], &q[..4]), None);
}

#[test]
fn angles_are_compared_across_plus_minus_pi() {
    // 3.1 and -3.1 are 2 pi - 6.2 apart, not 6.2; 0 and 2 pi are equal.
    let d = mean_joint_angle_difference(&constant(3.1, 5), &constant(-3.1, 5)).unwrap();
    assert!((d - (2.0 * PI - 6.2)).abs() < 1e-12, "{d}");
    let d = mean_joint_angle_difference(&constant(0.0, 5), &constant(2.0 * PI, 5)).unwrap();
    assert!(d < 1e-12, "{d}");
    let d = mean_joint_angle_difference(&constant(PI - 0.1, 5), &constant(-PI + 0.1, 5)).unwrap();
    assert!((d - 0.2).abs() < 1e-12, "{d}");
}

#[test]
fn jerk_of_polynomials() {
    let dt = 0.05;
    // Constant velocity and constant acceleration have no jerk.
    let lin: Vec<ArmAngles> = (0..20).map(|k| [[0.3 * k as f64 * dt; 4]; 2]).collect();
    assert!(mean_squared_jerk(&lin, dt).unwrap() < 1e-12);
    let quad: Vec<ArmAngles> = (0..20).map(|k| [[(k as f64 * dt).powi(2); 4]; 2]).collect();
    assert!(mean_squared_jerk(&quad, dt).unwrap() < 1e-9);
    // q = t^3 has jerk 6 everywhere: 36 squared.
    let cube: Vec<ArmAngles> = (0..20).map(|k| [[(k as f64 * dt).powi(3); 4]; 2]).collect();
    let j = mean_squared_jerk(&cube, dt).unwrap();
    assert!((j - 36.0).abs() < 1e-6, "{j}");
    assert_eq!(mean_squared_jerk(&cube[..3], dt), None);
    assert_eq!(mean_squared_jerk(&cube, 0.0), None);
}

#[test]
fn the_split_matches_table_one_and_never_tests_on_training_data() {
    for c in Category::ALL {
        let (train, test) = protocol_split(c);
        let total: usize = c.table1().iter().map(|x| x.1).sum();
        assert_eq!(train.len() + test.len(), total, "{}", c.name());
        let scenario = if c == Category::WaveHands { 2 } else { 1 };
        let n = c.table1().iter().find(|x| x.0 == scenario).unwrap().1;
        assert_eq!(train.len(), (0.75 * n as f64).round() as usize);
        assert!(train.iter().all(|r| r.1 == scenario));
        assert!(test.iter().all(|r| !train.contains(r)));
    }
    // Table I's totals: 29, 48, 46, 46, 55.
    let totals: Vec<usize> = Category::ALL
        .iter()
        .map(|c| c.table1().iter().map(|x| x.1).sum())
        .collect();
    assert_eq!(totals, [29, 48, 46, 46, 55]);
    // A split whose test holds a training recording is refused.
    let s = synthetic_split(Category::ShakeHands, 2017, Some(2)).unwrap();
    assert_eq!(s.test.len(), 2);
    let bad = Split {
        category: s.category.clone(),
        train: s.train.clone(),
        test: vec![s.test[0].clone(), s.train[3].clone()],
    };
    assert!(bad.check().is_err());
    assert!(s.check().is_ok());
}

#[test]
fn purposes_are_read_off_the_recorded_agent_2() {
    let g = |c, s, i| generate(c, s, i, 2017, &SynthConfig::default()).unwrap();
    assert_eq!(
        purpose(&g(Category::ShakeHands, 1, 0)).unwrap(),
        Purpose::Hold(vec![(1, 1)])
    );
    assert_eq!(
        purpose(&g(Category::HandOver, 1, 0)).unwrap(),
        Purpose::TakeCup
    );
    assert_eq!(
        purpose(&g(Category::WaveHands, 2, 0)).unwrap(),
        Purpose::Nothing
    );
    // A high five touches for less than the 0.4 s of holding.
    match purpose(&g(Category::HighFive, 1, 0)).unwrap() {
        Purpose::Approach((1, 1)) => {}
        Purpose::Hold(p) => assert!(p.contains(&(1, 1)), "{p:?}"),
        other => panic!("{other:?}"),
    }
    // Pull Up holds both crossed pairs.
    match purpose(&g(Category::PullUp, 1, 0)).unwrap() {
        Purpose::Hold(p) => assert!(p.contains(&(0, 1)) && p.contains(&(1, 0)), "{p:?}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn every_method_runs_within_the_limits_and_a_seeded_evaluation_repeats() {
    let split = synthetic_split(Category::ShakeHands, 2017, Some(2)).unwrap();
    let dir = std::env::temp_dir().join(format!("sag-eval-test-{}", std::process::id()));
    let run = || {
        let mut methods = default_methods();
        evaluate(&split, &mut methods, 2017, &dir, &|_| {}).unwrap()
    };
    let a = run();
    let names: Vec<&str> = a.iter().map(|s| s.method.as_str()).collect();
    assert_eq!(
        names,
        [
            "sag",
            "b1",
            "b2",
            "promp",
            "replay",
            "static-mean",
            "mean-trajectory",
            "copy-human",
            "sag",
            "b1",
            "b2",
            "promp",
            "replay",
            "static-mean",
            "mean-trajectory",
            "copy-human"
        ]
    );
    for s in &a {
        // The difference over time: every bin filled, and their mean near
        // the run's (bins hold about equal numbers of steps).
        assert_eq!(s.difference_over_time.len(), sag_eval::plot::PLOT_BINS);
        let bins: Vec<f64> = s.difference_over_time.iter().map(|b| b.unwrap()).collect();
        let mean = bins.iter().sum::<f64>() / bins.len() as f64;
        let d = s.mean_joint_angle_difference.unwrap();
        assert!((mean - d).abs() < 0.1 * d, "{mean} against {d}");
        assert_eq!(s.limit_interventions, 0, "{s:?}");
        // The robot's own motion may graze d_safe (eq. 13 plans to it
        // from where the person was; the servo and the base lag), but no
        // control step of it crosses the whole margin (over the 1064 runs
        // of the full synthetic evaluation the deepest step was 0.030 m).
        assert!(s.robot_intrusion < 0.05, "{s:?}");
        assert!(
            s.mean_joint_angle_difference
                .is_some_and(|d| d > 0.0 && d < PI)
        );
        assert!(s.success.is_some());
        // Only B2 plans offline, and it says how long it took.
        assert_eq!(s.method == "b2", s.planning_seconds > 0.0, "{s:?}");
    }
    // Every recorded step of every method within the joint limits.
    let b = Baxter::load().unwrap();
    let mut checked = 0;
    for rec in &split.test {
        for m in [
            "sag",
            "b1",
            "b2",
            "promp",
            "replay",
            "static-mean",
            "mean-trajectory",
            "copy-human",
        ] {
            let path = dir.join(&rec.meta.name).join(m).join("recording.jsonl");
            let text = std::fs::read_to_string(&path).unwrap();
            for line in text.lines() {
                let step: sag_sim::record::Step = serde_json::from_str(line).unwrap();
                for chain in [&b.left, &b.right] {
                    for (n, l) in chain.joint_names().iter().zip(chain.limits()) {
                        let q = step.robot.joints[n];
                        assert!(q >= l.lower - 1e-9 && q <= l.upper + 1e-9, "{m}: {n} = {q}");
                    }
                }
                checked += 1;
            }
        }
    }
    assert!(checked > 100);
    // The same seed gives the same scores, bit for bit (decision times
    // are wall-clock and left out).
    let strip = |v: &[sag_eval::Score]| -> Vec<sag_eval::Score> {
        v.iter()
            .map(|s| {
                let mut s = s.clone();
                s.step_time_median_s = None;
                s.step_time_p99_s = None;
                s.planning_seconds = 0.0;
                s
            })
            .collect()
    };
    let again = run();
    assert_eq!(strip(&a), strip(&again));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn b1_synthesises_from_the_nearest_examples() {
    use glam::{DVec2, DVec3};
    use sag_eval::b1::{Example, blend, nearest};
    use sag_eval::reference::Relative;
    let ex = |x: f64, facing: f64, a: f64| Example {
        key: [DVec3::new(x, 0.2, 1.0), DVec3::new(x, -0.2, 1.0)],
        relative: Relative {
            position: DVec2::new(1.0 + x, 0.0),
            facing,
        },
        hands: [DVec3::splat(x), DVec3::splat(-x)],
        angles: [[a; 4]; 2],
    };
    let examples = vec![
        ex(0.0, PI - 0.1, 3.0),
        ex(0.5, -PI + 0.1, -3.0),
        ex(0.1, 3.0, 3.1),
    ];
    // The nearest to x = 0.05 are the first and the third, in that order
    // (equal distances keep example order).
    let key = [DVec3::new(0.05, 0.2, 1.0), DVec3::new(0.05, -0.2, 1.0)];
    let near = nearest(&examples, &key, 2);
    assert_eq!(near, vec![&examples[0], &examples[2]]);
    // A blend of one is itself; angles and facings average on the circle
    // (PI - 0.1 and -PI + 0.1 average to PI, not 0).
    assert_eq!(blend(&[&examples[0]]).unwrap(), examples[0]);
    let b = blend(&[&examples[0], &examples[1]]).unwrap();
    assert!(
        (b.relative.facing.abs() - PI).abs() < 1e-12,
        "{}",
        b.relative.facing
    );
    assert!((b.relative.position.x - 1.25).abs() < 1e-12);
    assert!(
        (b.angles[0][0].abs() - PI).abs() < 0.2,
        "{}",
        b.angles[0][0]
    );
    assert!(blend(&[]).is_none());
}

#[test]
fn promp_conditioning_is_gaussian_conditioning() {
    use sag_eval::promp::{BASES, basis};
    // The basis is a partition of unity peaking at its centres.
    for z in [0.0, 0.13, 0.5, 0.97, 1.0] {
        let b = basis(z);
        assert!((b.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
    assert_eq!(
        (0..BASES)
            .max_by(|a, c| basis(0.0)[*a].total_cmp(&basis(0.0)[*c]))
            .unwrap(),
        0
    );
    // Trained on recordings, conditioning on no observation gives the
    // prior mean; on observations, a posterior whose prediction of the
    // observed angles is closer to them than the prior's, and a likelihood
    // that prefers the duration the observations were made at.
    let split = synthetic_split(Category::ShakeHands, 2017, Some(1)).unwrap();
    let mut m = sag_eval::ProMp::default();
    sag_eval::Method::train(&mut m, "shake-hands", &split.train, 2017).unwrap();
    let model = m.model().unwrap();
    let (w, ll) = model.condition(&[], 3.0, 0.1).unwrap();
    assert_eq!(w, model.mean);
    assert_eq!(ll, 0.0);
    // Observations made from the prior mean itself at a 4 s duration,
    // shifted by 0.2 rad on every angle.
    let d = 4.0;
    let predict = |w: &[f64], t: f64, dof: usize| -> f64 {
        let phi = basis(t / d);
        (0..BASES).map(|b| phi[b] * w[dof * BASES + b]).sum()
    };
    let obs: Vec<(f64, [f64; 8])> = (0..8)
        .map(|k| {
            let t = 0.25 * k as f64;
            (
                t,
                std::array::from_fn(|dof| predict(&model.mean, t, dof) + 0.2),
            )
        })
        .collect();
    let (post, _) = model.condition(&obs, d, 0.1).unwrap();
    let err = |w: &[f64]| -> f64 {
        obs.iter()
            .map(|(t, y)| {
                (0..8)
                    .map(|dof| (predict(w, *t, dof) - y[dof]).abs())
                    .sum::<f64>()
            })
            .sum()
    };
    assert!(
        err(&post) < 0.8 * err(&model.mean),
        "{} {}",
        err(&post),
        err(&model.mean)
    );
    // Trusting the observations more moves the posterior closer to them.
    let (sharp, _) = model.condition(&obs, d, 0.01).unwrap();
    assert!(err(&sharp) < err(&post), "{} {}", err(&sharp), err(&post));
    // Unshifted observations at 4 s are likelier under 4 s than under 2 s.
    let exact: Vec<(f64, [f64; 8])> = (0..8)
        .map(|k| {
            let t = 0.4 * k as f64;
            (t, std::array::from_fn(|dof| predict(&model.mean, t, dof)))
        })
        .collect();
    let (_, at4) = model.condition(&exact, 4.0, 0.1).unwrap();
    let (_, at2) = model.condition(&exact, 2.0, 0.1).unwrap();
    assert!(at4 > at2, "{at4} <= {at2}");
}

#[test]
fn b2_inverse_kinematics_reaches_what_the_arm_can_reach() {
    use sag_eval::b2::{PlannerSettings, inverse_kinematics};
    let b = Baxter::load().unwrap();
    let settings = PlannerSettings::default();
    let full = |q: [f64; 4]| [q[0], q[1], q[2], q[3], 0.0, 0.0, 0.0];
    let from = [0.0, -0.55, 0.0, 0.75];
    for (chain, q) in [
        (&b.right, [0.4, -0.2, 0.3, 1.2]),
        (&b.right, [-0.6, 0.4, -0.5, 0.6]),
        (&b.left, [0.3, -0.8, 1.0, 1.8]),
        (&b.left, [-0.2, 0.1, 0.0, 0.2]),
    ] {
        let target = chain.tip_position(&full(q)).unwrap();
        let got = inverse_kinematics(chain, chain.limits(), from, target, &settings).unwrap();
        let reached = chain.tip_position(&full(got)).unwrap();
        assert!(
            (reached - target).length() < 0.01,
            "{q:?}: {got:?} puts the hand {} m off",
            (reached - target).length()
        );
    }
    // Out of reach (3 m ahead): the arm stretches towards it, within its
    // limits, and the hand ends closer than it started.
    let far = glam::DVec3::new(3.0, -0.3, 0.3);
    let got = inverse_kinematics(&b.right, b.right.limits(), from, far, &settings).unwrap();
    for (v, l) in got.iter().zip(b.right.limits()) {
        assert!(*v >= l.lower && *v <= l.upper);
    }
    let before = (b.right.tip_position(&full(from)).unwrap() - far).length();
    let after = (b.right.tip_position(&full(got)).unwrap() - far).length();
    assert!(after < before - 0.2, "{before} -> {after}");
}

#[test]
fn b2_plans_around_what_is_in_the_way() {
    use sag_eval::b2::{PlannerSettings, plan_arm};
    use sag_hal::{ArmSide, RobotGeometry};
    use sag_kinematics::geometry::Capsule;
    let b = Baxter::load().unwrap();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    let settings = PlannerSettings::default();
    let d_safe = 0.05;
    let full = |q: [f64; 4]| vec![q[0], q[1], q[2], q[3], 0.0, 0.0, 0.0];
    let left = [0.3, -0.55, 0.0, 0.75];
    // The right hand swings from one side to the other; a ball sits where
    // the straight swing in joint space passes.
    let start = [-0.9, -0.3, 0.0, 0.6];
    let goal = [0.5, -0.3, 0.0, 0.6];
    let mid = b.right.tip_position(&full([-0.2, -0.3, 0.0, 0.6])).unwrap();
    let ball = vec![Capsule {
        name: "human_right_hand".into(),
        link: None,
        a: mid,
        b: mid,
        radius: 0.12,
    }];
    let clearance = |q: [f64; 4]| {
        geometry
            .clearance([&full(left), &full(q)], &[ArmSide::Right], &ball)
            .unwrap()
    };
    assert!(clearance(start) >= d_safe && clearance(goal) >= d_safe);
    let straight: Vec<[f64; 4]> = (0..=20)
        .map(|k| {
            let a = k as f64 / 20.0;
            std::array::from_fn(|j| start[j] + a * (goal[j] - start[j]))
        })
        .collect();
    assert!(straight.iter().any(|q| clearance(*q) < d_safe));
    let plan = |seed: u64| {
        plan_arm(
            &geometry,
            ArmSide::Right,
            [left, start],
            goal,
            &ball,
            &[],
            d_safe,
            &settings,
            seed,
        )
        .unwrap()
    };
    let path = plan(7);
    assert_eq!(path.first(), Some(&start));
    assert_eq!(path.last(), Some(&goal));
    let straight_length: f64 = (0..4)
        .map(|j| (goal[j] - start[j]).powi(2))
        .sum::<f64>()
        .sqrt();
    let mut length = 0.0;
    for w in path.windows(2) {
        let step = (0..4)
            .map(|j| (w[1][j] - w[0][j]).powi(2))
            .sum::<f64>()
            .sqrt();
        // Checked every extension step: no jump over the ball (where the
        // two trees met, the path skips the vertex they met at, which was
        // checked too: two steps).
        assert!(step <= 2.0 * settings.extend + 1e-9, "a step of {step} rad");
        length += step;
    }
    for q in &path {
        assert!(clearance(*q) >= d_safe, "{q:?} is {} m away", clearance(*q));
    }
    assert!(
        length > straight_length + 0.05,
        "{length} vs {straight_length}"
    );
    // Seeded: the same seed plans the same path.
    assert_eq!(plan(7), path);
    // A goal inside the ball is refused; allowed to touch it, it is not.
    let inside = [-0.2, -0.3, 0.0, 0.6];
    let refused = plan_arm(
        &geometry,
        ArmSide::Right,
        [left, start],
        inside,
        &ball,
        &[],
        d_safe,
        &settings,
        7,
    );
    assert!(refused.is_none());
    // (The hand's and the wrist's capsules both reach into the ball.)
    let allowed: Vec<(String, String)> = geometry.arms[1]
        .names()
        .map(|n| (n.to_owned(), "human_right_hand".to_owned()))
        .collect();
    let touching = plan_arm(
        &geometry,
        ArmSide::Right,
        [left, start],
        inside,
        &ball,
        &allowed,
        d_safe,
        &settings,
        7,
    );
    assert!(touching.is_some());
}

#[test]
fn b2_paths_are_timed_by_the_slowest_joint() {
    use sag_eval::b2::TimedPath;
    let p = TimedPath::timed(
        vec![[0.0; 4], [1.0, 1.0, 0.0, 0.0], [1.0, 1.0, 0.0, -3.0]],
        [1.0, 2.0, 1.0, 1.5],
    );
    // s0 needs 1 s for its radian (s1 only 0.5 s); then e1 needs 2 s.
    assert_eq!(p.times, vec![0.0, 1.0, 3.0]);
    assert_eq!(p.at(-1.0), [0.0; 4]);
    assert_eq!(p.at(0.5), [0.5, 0.5, 0.0, 0.0]);
    assert_eq!(p.at(2.0), [1.0, 1.0, 0.0, -1.5]);
    assert_eq!(p.at(9.0), [1.0, 1.0, 0.0, -3.0]);
    assert!((p.length() - (2f64.sqrt() + 3.0)).abs() < 1e-12);
    assert_eq!(TimedPath::still([0.1; 4]).at(5.0), [0.1; 4]);
}

#[test]
fn clearance_violations_count_the_robots_motion_not_the_persons() {
    use sag_eval::metric::robot_clearance;
    let robot_clearance_violations =
        |steps: &[sag_sim::record::Step],
         seq: &sag_skeleton::Sequence,
         g: &RobotGeometry,
         d: f64| { robot_clearance(steps, seq, g, d).map(|c| c.violations) };
    use sag_hal::RobotGeometry;
    use sag_skeleton::Joint;
    let seq = generate(Category::PullUp, 1, 0, 2017, &SynthConfig::default()).unwrap();
    let dir = std::env::temp_dir().join(format!("sag-eval-clear-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run =
        sag_sim::replay::replay(&seq, &sag_sim::replay::ReplayOptions::default(), &dir).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let b = Baxter::load().unwrap();
    let geometry = RobotGeometry::baxter(&b).unwrap();
    // A robot that never moves answers for nothing, wherever the person goes.
    let still: Vec<sag_sim::record::Step> = run
        .steps
        .iter()
        .map(|s| {
            let mut s = s.clone();
            s.robot = run.steps[0].robot.clone();
            s
        })
        .collect();
    assert_eq!(
        robot_clearance_violations(&still, &seq, &geometry, 0.05).unwrap(),
        0
    );
    // Driving the base through the person's pelvis, 2 cm a step, does.
    let start = run.steps[0].robot.base;
    let pelvis = seq.agent1[0].get(Joint::SpineBase).unwrap();
    let gap = glam::DVec2::new(pelvis.x - start[0], pelvis.y - start[1]);
    let steps = (gap.length() / 0.02).ceil() as usize;
    let into: Vec<sag_sim::record::Step> = still
        .iter()
        .take(steps)
        .enumerate()
        .map(|(k, s)| {
            let mut s = s.clone();
            let p = glam::DVec2::new(start[0], start[1]) + gap * (k as f64 / steps as f64);
            s.robot.base = [p.x, p.y, start[2]];
            s
        })
        .collect();
    let n = robot_clearance_violations(&into, &seq, &geometry, 0.05).unwrap();
    assert!(n >= 5, "{n} of {} steps", into.len());
    // Each step went 2 cm deeper.
    let deepest = robot_clearance(&into, &seq, &geometry, 0.05)
        .unwrap()
        .intrusion;
    assert!((deepest - 0.02).abs() < 0.01, "{deepest}");
    // Backing away again is not a violation.
    let out: Vec<sag_sim::record::Step> = into.iter().rev().cloned().collect();
    let back = robot_clearance_violations(&out, &seq, &geometry, 0.05).unwrap();
    assert!(back < n / 2, "{back} backing away against {n} driving in");
}
