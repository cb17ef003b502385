//! Diagnostic, not run by default: Alg. 1 against every held-out test
//! recording of every interaction, one line per recording and a tally per
//! interaction. `cargo test --release -p sag-run --test scan -- --ignored
//! --nocapture`. Settings by environment:
//! - `SAG_SEEDS`: the corpus, learner and sampler seeds, comma-separated
//!   (default 2017; `SAG_SEED` is read too); with several, a table of each
//!   interaction's outcome over the seeds ends the output.
//! - `SAG_CORPUS_SEED=N` or `SAG_LEARNER_SEED=N`: that part fixed at `N`
//!   while `SAG_SEEDS` varies the others (the corpus is the training and
//!   test recordings; the learner's seed is the Gibbs sampler's, and the
//!   robot's sampler follows it), to tell which part the outcome's spread
//!   over seeds comes from. `SAG_TRAIN_SEED=N` and `SAG_TEST_SEED=N` fix
//!   the training or the test recordings alone.
//! - `SAG_CATEGORY`: one interaction only.
//! - `SAG_MERGE_STILL`: the agents (`1`, `2` or `1,2`) whose still
//!   stretches the learner joins (`LearnConfig::merge_still`).
//! - `SAG_ROBOT_MOTION=likelihood`: the robot's candidate actions scored
//!   by their likelihood, the paper's posterior
//!   (`InferenceConfig::robot_motion`; default typicality).
//! - `SAG_RESTARTS=K`: the learner's independent restarts per stage
//!   (`LearnConfig::restarts`; default 3).
//! - `SAG_ACTIONS=A,B`: the sizes of agent 1's and agent 2's atomic-action
//!   dictionaries (`LearnConfig::actions`; by default each agent's chosen
//!   by BIC, as `sag learn` does; `SAG_ACTIONS=auto` says so).
//! - `SAG_PRUNE=T,C`: the learner's pruning thresholds of transitions and
//!   concurrency (`LearnConfig::prune_transitions`, `prune_concurrency`;
//!   default the paper's 0.05,0.1).
//! - `SAG_SAMPLES=K`: statuses sampled per (joint sub-task, robot action)
//!   pair (`InferenceConfig::samples`; default 2).
//! - `SAG_FROM_START=K`: a new robot action's final state drawn given
//!   where the arm is, with `K` hand proposals (`StatusConfig::from_start`
//!   and `hand_proposals`; 0 turns it off).
//! - `SAG_RECORDING`: only the test recordings whose name contains it.
//! - `SAG_KEEP=DIR`: each run's files (`sag run`'s: recording.jsonl,
//!   summary.json, ...) kept in `DIR/SEED/RECORDING/`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::print_stderr)]

mod common;

use sag_learn::LearnConfig;
use sag_run::{RunOptions, run_in_sim};
use sag_synth::{Category, SynthConfig, generate, protocol_split};

/// One interaction's outcome at one seed.
struct Tally {
    runs: usize,
    /// Contact (Shake Hands, Pull Up), within 0.15 m (High Five), the cup
    /// taken (Hand Over), the right arm ranging over 0.6 m (Wave Hands).
    purpose: usize,
    left_raised: usize,
    violations: usize,
    /// Arm commands the guard cut for the robot's own body.
    body_cuts: usize,
    mjad: f64,
}

fn env_list<T: std::str::FromStr>(name: &str) -> Option<Vec<T>> {
    let v = std::env::var(name).ok()?;
    Some(v.split(',').filter_map(|x| x.trim().parse().ok()).collect())
}

#[test]
#[ignore]
fn every_test_recording() {
    let seeds = env_list("SAG_SEEDS")
        .or_else(|| env_list("SAG_SEED"))
        .unwrap_or_else(|| vec![2017]);
    let merge = env_list("SAG_MERGE_STILL").unwrap_or_default();
    let dir = std::env::temp_dir().join(format!("sag-scan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let only = std::env::var("SAG_CATEGORY").ok();
    let mut table: Vec<(Category, u64, Tally)> = Vec::new();
    for &seed in &seeds {
        for c in Category::ALL {
            if only.as_deref().is_some_and(|o| o != c.name()) {
                continue;
            }
            let t = scan(c, seed, &merge, &dir);
            table.push((c, seed, t));
        }
    }
    if seeds.len() > 1 {
        eprintln!("\nover seeds {seeds:?} (merge_still agents {merge:?}):");
        for c in Category::ALL {
            let rows: Vec<&Tally> = table.iter().filter(|r| r.0 == c).map(|r| &r.2).collect();
            if rows.is_empty() {
                continue;
            }
            let per: Vec<String> = rows.iter().map(|t| t.purpose.to_string()).collect();
            let sum = |f: fn(&Tally) -> usize| rows.iter().map(|t| f(t)).sum::<usize>();
            eprintln!(
                "{:12} purpose {} = {}/{}; left arm raised {}; clearance violations {}; body cuts {}; mean joint-angle difference {:.3}",
                c.name(),
                per.join(" "),
                sum(|t| t.purpose),
                sum(|t| t.runs),
                sum(|t| t.left_raised),
                sum(|t| t.violations),
                sum(|t| t.body_cuts),
                rows.iter().map(|t| t.mjad).sum::<f64>() / rows.len() as f64
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn scan(c: Category, seed: u64, merge: &[u64], dir: &std::path::Path) -> Tally {
    let (_, test) = protocol_split(c);
    let mut cfg = LearnConfig::default();
    cfg.merge_still = [merge.contains(&1), merge.contains(&2)];
    if let Some(k) = std::env::var("SAG_RESTARTS")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        cfg.restarts = k;
    }
    if std::env::var("SAG_ACTIONS").is_ok_and(|v| v == "auto") {
        cfg.actions = sag_learn::ActionSizes::Chosen(sag_learn::sizes::SIZES.to_vec());
    }
    if let Some([a, b]) = env_list("SAG_ACTIONS").and_then(|v| <[u64; 2]>::try_from(v).ok()) {
        cfg.actions = sag_learn::ActionSizes::Fixed([a as usize, b as usize]);
    }
    if let Some([t, c]) = env_list("SAG_PRUNE").and_then(|v| <[f64; 2]>::try_from(v).ok()) {
        cfg.prune_transitions = t;
        cfg.prune_concurrency = c;
    }
    let fixed = |name: &str| std::env::var(name).ok().and_then(|v| v.parse::<u64>().ok());
    let corpus = fixed("SAG_CORPUS_SEED").unwrap_or(seed);
    let learner = fixed("SAG_LEARNER_SEED").unwrap_or(seed);
    let trained = fixed("SAG_TRAIN_SEED").unwrap_or(corpus);
    let tested = fixed("SAG_TEST_SEED").unwrap_or(corpus);
    let auto = matches!(cfg.actions, sag_learn::ActionSizes::Chosen(_));
    let g = common::trained_from(c, trained, learner, cfg);
    if auto {
        eprintln!(
            "{} (seed {seed}): {} / {} atomic actions by BIC",
            c.name(),
            g.actions[0].len(),
            g.actions[1].len()
        );
    }
    let mut opts = RunOptions::default();
    opts.seed = learner;
    if std::env::var("SAG_ROBOT_MOTION").is_ok_and(|v| v == "likelihood") {
        opts.runner.inference.robot_motion = sag_infer::RobotMotionScore::Likelihood;
    }
    if let Some(k) = std::env::var("SAG_SAMPLES")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        opts.runner.inference.samples = k;
    }
    if let Some(k) = std::env::var("SAG_FROM_START")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        opts.runner.inference.status.from_start = k > 0;
        opts.runner.inference.status.hand_proposals = k;
    }
    let (mut n, mut contact, mut near, mut cup, mut lim, mut viol) = (0, 0, 0, 0, 0, 0);
    let mut cuts = 0;
    let mut raised = [0usize; 2];
    let (mut mjad, mut compared) = (0.0, 0usize);
    let mut times = Vec::new();
    let only = std::env::var("SAG_RECORDING").ok();
    let keep = std::env::var_os("SAG_KEEP").map(std::path::PathBuf::from);
    for &(c2, s, i) in &test {
        let seq = generate(c2, s, i, tested, &SynthConfig::default()).unwrap();
        if only.as_deref().is_some_and(|o| !seq.meta.name.contains(o)) {
            continue;
        }
        let out = match &keep {
            Some(k) => k.join(seed.to_string()).join(&seq.meta.name),
            None => dir.to_path_buf(),
        };
        std::fs::create_dir_all(&out).unwrap();
        let r = match run_in_sim(&g, &seq, &opts, &out) {
            Ok(r) => {
                let own = common::body_cuts(&r);
                cuts += own;
                if own > 0 {
                    eprintln!(
                        "{}: {own} arm commands cut for the robot's body",
                        seq.meta.name
                    );
                }
                r.summary
            }
            Err(e) => {
                eprintln!("{}: error: {e}", seq.meta.name);
                continue;
            }
        };
        n += 1;
        contact += usize::from(r.contact == Some(true));
        near += usize::from(r.min_target_distance.is_some_and(|d| d < 0.15));
        cup += usize::from(r.cup_taken == Some(true));
        lim += r.limit_interventions;
        viol += r.robot_clearance_violations;
        for (k, e) in r.hand_extent.iter().enumerate() {
            raised[k] += usize::from(*e > 0.6);
        }
        if let Some(d) = r.mean_joint_angle_difference {
            mjad += d;
            compared += 1;
        }
        times.push(r.step_time_median_s);
        eprintln!(
            "{}: hands {:.2} {:.2} contact {:?} longest {:.2} closest {:.3} cup {:?} mjad {:.3} clearance {:.3} violations {} limits {} collisions {} median {:.2} ms p99 {:.2} ms",
            r.source,
            r.hand_extent[0],
            r.hand_extent[1],
            r.contact,
            r.longest_contact_s.unwrap_or(0.0),
            r.min_target_distance.unwrap_or(f64::NAN),
            r.cup_taken,
            r.mean_joint_angle_difference.unwrap_or(f64::NAN),
            r.min_clearance,
            r.robot_clearance_violations,
            r.limit_interventions,
            r.collision_interventions,
            r.step_time_median_s * 1e3,
            r.step_time_p99_s * 1e3
        );
    }
    times.sort_by(f64::total_cmp);
    let mjad = mjad / compared.max(1) as f64;
    eprintln!(
        "== {} (seed {seed}): {n} runs; contact {contact}, within 0.15 m {near}, cup {cup}; hands ranging over 0.6 m {} {}; mean joint-angle difference {:.3}; limit interventions {lim}; robot clearance violations {viol}; body cuts {cuts}; median decision {:.2} ms",
        c.name(),
        raised[0],
        raised[1],
        mjad,
        times.get(times.len() / 2).copied().unwrap_or(0.0) * 1e3
    );
    Tally {
        runs: n,
        purpose: match c {
            Category::ShakeHands | Category::PullUp => contact,
            Category::HighFive => near,
            Category::HandOver => cup,
            Category::WaveHands => raised[1],
        },
        left_raised: raised[0],
        violations: viol,
        body_cuts: cuts,
        mjad,
    }
}
