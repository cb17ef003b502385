//! The learning run: grounding, each agent's atomic-action stage (at a
//! fixed size or walking the sizes by BIC), the joint sub-task stage, and
//! the grammar; restarts in parallel, the best posterior kept.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;
use sag_aog::{Interval, ParseGraphs, Provenance, action_features, labels_of, subtask_features};
use sag_skeleton::clean::clean;
use sag_skeleton::grounding::{Grounding, ground};
use sag_skeleton::{Agent, Sequence};

use crate::construct::{agreement, build, table};
use crate::gibbs::{ActionStage, Chain, ChainError, Stage, SubtaskFeat, SubtaskStage};
use crate::proposals::{action_proposals, subtask_proposals};
use crate::sizes::{self, ActionSizes, SizeChoice};
use crate::{LearnConfig, LearnError, Learned, Observer, Progress, StageName, Tagged};

/// A finished chain, the sweeps it ran, and its log posterior.
pub(crate) type Run<S> = (Chain<S>, usize, f64);

/// Runs `restarts` chains and returns every one of them in restart order
/// with the index of the best by log posterior (ties: the lowest restart).
fn best_chain<S>(
    stage: S,
    stage_name: StageName,
    k: usize,
    feats: &[Vec<S::Feat>],
    cfg: &LearnConfig,
    salt: u64,
    observer: &dyn Observer,
) -> Result<(Vec<Run<S>>, usize), LearnError>
where
    S: Stage + Clone + Send + Sync,
    S::Feat: Send + Sync,
    S::Stats: Send,
    S::Model: Send,
{
    let name = format!("{stage_name:?}");
    let wrap = |source: ChainError| LearnError::Chain {
        stage: name.clone(),
        source,
    };
    let runs: Vec<Result<Run<S>, LearnError>> = (0..cfg.restarts.max(1))
        .into_par_iter()
        .map(|r| {
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(
                cfg.seed
                    ^ salt.wrapping_mul(0x9E37_79B9_7F4A_7C15)
                    ^ (r as u64).wrapping_mul(0xD1B5_4A32_D192_ED03),
            );
            let mut chain = Chain::random(stage.clone(), k, feats.to_vec(), cfg.alpha, &mut rng)
                .map_err(wrap)?;
            let mut sweeps = 0;
            for s in 0..cfg.sweeps {
                let temperature = cfg.anneal.temperature(s);
                let changed = chain.sweep(temperature, &mut rng).map_err(wrap)?;
                sweeps = s + 1;
                observer.sweep(&Progress {
                    job: 0,
                    stage: stage_name,
                    restart: r,
                    sweep: s,
                    changed,
                    log_posterior: chain.log_posterior(),
                    temperature,
                });
                // Converged only once the schedule has cooled to its end: a
                // sweep without changes at a high temperature is chance,
                // not a maximum (the chain used to stop there, often after
                // five sweeps at T = 1.8).
                if changed == 0 && temperature <= cfg.anneal.t_min {
                    break;
                }
            }
            let lp = chain.log_posterior();
            Ok((chain, sweeps, lp))
        })
        .collect();
    let runs: Vec<Run<S>> = runs.into_iter().collect::<Result<_, _>>()?;
    let mut best: Option<usize> = None;
    for (i, run) in runs.iter().enumerate() {
        if best.is_none_or(|b| run.2 > runs[b].2) {
            best = Some(i);
        }
    }
    let b = best.ok_or_else(|| LearnError::Config("no restarts".into()))?;
    Ok((runs, b))
}

/// Learns several categories at once: the jobs `(category, sequences)` run in
/// parallel with rayon, and each runs its restarts in parallel as [`learn`]
/// does. Results come in the order of `jobs`, each the one [`learn`] gives
/// for that job alone, bit for bit (every random stream is seeded from the
/// config, not from the schedule); reports carry the job's index in
/// [`Progress::job`].
pub fn learn_many(
    jobs: &[(&str, &[Sequence])],
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Vec<Result<Learned, LearnError>> {
    jobs.par_iter()
        .enumerate()
        .map(|(job, (category, seqs))| {
            learn(
                category,
                seqs,
                cfg,
                &Tagged {
                    inner: observer,
                    job,
                },
            )
        })
        .collect()
}

/// Learns the ST-AOG of `category` from its training sequences.
///
/// ```
/// use sag_learn::{LearnConfig, Silent, learn};
/// use sag_synth::{Category, SynthConfig, generate};
///
/// let seqs: Vec<_> = (0..6)
///     .map(|i| generate(Category::ShakeHands, 1, i, 2017, &SynthConfig::default()))
///     .collect::<Result<_, _>>()?;
/// let mut cfg = LearnConfig::default();
/// cfg.restarts = 1;
/// let learned = learn("shake-hands", &seqs, &cfg, &Silent)?;
/// assert_eq!(learned.parses.len(), 6);
/// assert_eq!(learned.grammar.subtasks.len(), cfg.joint_subtasks);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn learn(
    category: &str,
    seqs: &[Sequence],
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Result<Learned, LearnError> {
    if seqs.is_empty() {
        return Err(LearnError::NoData);
    }
    if cfg.joint_subtasks < 2 {
        return Err(LearnError::Config(
            "every dictionary needs at least 2 labels (adjacent intervals must differ)".into(),
        ));
    }
    cfg.actions.check()?;
    if !(cfg.alpha > 0.0) {
        return Err(LearnError::Config("alpha must be positive".into()));
    }
    let data = prepare(seqs, cfg)?;
    // 1. Atomic actions, per agent: the two agents' stages are independent
    // (each chain seeded from the config, the agent and the restart), so
    // they run side by side.
    let (one, two) = rayon::join(
        || agent_stage(&data, Agent::One, cfg, observer),
        || agent_stage(&data, Agent::Two, cfg, observer),
    );
    let (one, two) = (one?, two?);
    let choice = match &cfg.actions {
        ActionSizes::Fixed(_) => None,
        ActionSizes::Chosen(sizes) => Some(SizeChoice {
            sizes: sizes.clone(),
            bic: [one.1.clone(), two.1.clone()],
            chosen: [one.0.chain.k, two.0.chain.k],
        }),
    };
    finish(category, data, [one.0, two.0], choice, cfg, observer)
}

/// The training sequences that could be cleaned and grounded, and the
/// others with why.
struct Prepared<'a> {
    seqs: Vec<&'a Sequence>,
    groundings: Vec<Grounding>,
    skipped: Vec<(String, String)>,
}

/// Grounds every sequence; one that cannot be grounded (a tracking gap
/// longer than cleaning fills) is skipped and reported, not fatal.
fn prepare<'a>(seqs: &'a [Sequence], cfg: &LearnConfig) -> Result<Prepared<'a>, LearnError> {
    let grounded: Vec<Result<Grounding, sag_skeleton::SkeletonError>> = seqs
        .par_iter()
        .map(|s| {
            let mut s2 = s.clone();
            clean(&mut s2, &cfg.clean)?;
            ground(&s2, &cfg.grounding)
        })
        .collect();
    let mut skipped = Vec::new();
    let mut kept = Vec::new();
    let mut groundings = Vec::new();
    for (s, g) in seqs.iter().zip(grounded) {
        match g {
            Ok(g) => {
                kept.push(s);
                groundings.push(g);
            }
            Err(e) => skipped.push((s.meta.name.clone(), e)),
        }
    }
    if kept.is_empty() {
        let (name, source) = skipped.swap_remove(0);
        return Err(LearnError::NothingGrounded { name, source });
    }
    let skipped = skipped
        .into_iter()
        .map(|(n, e)| (n, e.to_string()))
        .collect();
    Ok(Prepared {
        seqs: kept,
        groundings,
        skipped,
    })
}

/// Each sequence's proposed intervals with the labels a chain gave them.
fn labelled(ranges: &[Vec<std::ops::Range<usize>>], labels: &[Vec<usize>]) -> Vec<Vec<Interval>> {
    ranges
        .iter()
        .zip(labels)
        .map(|(ivs, labels)| {
            ivs.iter()
                .zip(labels)
                .map(|(r, &label)| Interval {
                    range: r.clone(),
                    label,
                })
                .collect()
        })
        .collect()
}

/// One agent's atomic-action stage at one dictionary size: the interval
/// proposals of each sequence, the winning chain and the sweeps it ran.
struct AgentActions {
    intervals: Vec<Vec<std::ops::Range<usize>>>,
    chain: Chain<ActionStage>,
    sweeps: usize,
}

/// Agent `agent`'s atomic-action stage at the size `cfg.actions` gives it,
/// or at the size chosen by the walk of [`ActionSizes::Chosen`] with the
/// BIC of every size tried (empty for a fixed size).
fn agent_stage(
    data: &Prepared<'_>,
    agent: Agent,
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Result<(AgentActions, Vec<f64>), LearnError> {
    let i = agent.index();
    let mut intervals = Vec::with_capacity(data.seqs.len());
    let mut feats = Vec::with_capacity(data.seqs.len());
    for (s, g) in data.seqs.iter().zip(&data.groundings) {
        let ivs = action_proposals(s, g, agent, cfg)?;
        feats.push(
            ivs.iter()
                .map(|r| action_features(g, agent, r.clone()).prepare())
                .collect::<Vec<_>>(),
        );
        intervals.push(ivs);
    }
    let run = |k: usize| -> Result<AgentActions, LearnError> {
        let stage = ActionStage { limits: cfg.limits };
        let (mut runs, best) = best_chain(
            stage,
            StageName::Actions(i as u8 + 1),
            k,
            &feats,
            cfg,
            1 + i as u64,
            observer,
        )?;
        let (chain, sweeps, _) = runs.swap_remove(best);
        Ok(AgentActions {
            intervals: intervals.clone(),
            chain,
            sweeps,
        })
    };
    match &cfg.actions {
        ActionSizes::Fixed(k) => Ok((run(k[i])?, Vec::new())),
        ActionSizes::Chosen(sizes) => {
            let mut bics = Vec::with_capacity(sizes.len());
            let mut best: Option<(AgentActions, f64)> = None;
            for &k in sizes {
                let here = run(k)?;
                let parses = labelled(&here.intervals, here.chain.labels());
                let b = sizes::bic(
                    here.chain.models(),
                    &table(here.chain.transitions()),
                    &data.groundings,
                    &parses,
                    agent,
                );
                bics.push(b);
                match &best {
                    Some((_, lowest)) if !(b < *lowest) => break,
                    _ => best = Some((here, b)),
                }
            }
            let (chosen, _) = best.ok_or_else(|| {
                LearnError::Config("atomic-action sizes: no size to choose from".into())
            })?;
            Ok((chosen, bics))
        }
    }
}

/// The joint sub-task stage on the agents' atomic actions, and the ST-AOG.
fn finish(
    category: &str,
    data: Prepared<'_>,
    agents: [AgentActions; 2],
    sizes: Option<SizeChoice>,
    cfg: &LearnConfig,
    observer: &dyn Observer,
) -> Result<Learned, LearnError> {
    let Prepared {
        seqs,
        groundings,
        skipped,
    } = data;
    let actions = [agents[0].chain.k, agents[1].chain.k];
    let mut sweeps = [agents[0].sweeps, agents[1].sweeps, 0];
    // Per-frame action labels.
    let per_frame = |a: &AgentActions| -> Vec<Vec<usize>> {
        labelled(&a.intervals, a.chain.labels())
            .iter()
            .zip(&groundings)
            .map(|(ivs, g)| labels_of(ivs, g.len()))
            .collect()
    };
    let (s1, s2) = (per_frame(&agents[0]), per_frame(&agents[1]));
    // 2. Joint sub-tasks.
    let mut joint_intervals = Vec::with_capacity(seqs.len());
    let mut feats = Vec::with_capacity(seqs.len());
    for (n, (s, g)) in seqs.iter().zip(&groundings).enumerate() {
        let ivs = subtask_proposals(s, g, cfg)?;
        feats.push(
            ivs.iter()
                .map(|r| {
                    let mut histogram = [vec![0u32; actions[0]], vec![0u32; actions[1]]];
                    for t in r.clone() {
                        histogram[0][s1[n][t]] += 1;
                        histogram[1][s2[n][t]] += 1;
                    }
                    SubtaskFeat {
                        features: subtask_features(g, r.clone()).prepare(),
                        histogram,
                    }
                })
                .collect::<Vec<_>>(),
        );
        joint_intervals.push(ivs);
    }
    let stage = SubtaskStage {
        limits: cfg.limits,
        actions,
        alpha: cfg.alpha,
    };
    let (joint_runs, best) = best_chain(
        stage,
        StageName::Subtasks,
        cfg.joint_subtasks,
        &feats,
        cfg,
        3,
        observer,
    )?;
    let (joint_chain, n, _) = &joint_runs[best];
    sweeps[2] = *n;
    // 3. The grammar.
    let parses: Vec<ParseGraphs> = labelled(&joint_intervals, joint_chain.labels())
        .iter()
        .zip(&groundings)
        .zip(s1.iter().zip(&s2))
        .map(|((ivs, g), (s1, s2))| ParseGraphs {
            j: labels_of(ivs, g.len()),
            s1: s1.clone(),
            s2: s2.clone(),
        })
        .collect();
    let action_chains = [&agents[0].chain, &agents[1].chain];
    let mut grammar = build(category, action_chains, joint_chain, cfg);
    let restart_log_posteriors: Vec<f64> = joint_runs.iter().map(|r| r.2).collect();
    let agreement = agreement(&grammar, &joint_runs, cfg);
    // The learner's own posterior, from its interval tables.
    let mut total = 0.0;
    for chain in action_chains {
        total += chain.log_posterior();
    }
    total += joint_chain.log_posterior();
    let chosen = match &sizes {
        Some(c) => format!(" (chosen by BIC from {:?})", c.sizes),
        None => String::new(),
    };
    grammar.provenance = Provenance {
        sequences: seqs.len(),
        seed: cfg.seed,
        log_posterior: total,
        frame_rate: seqs.iter().map(|s| s.fps).sum::<f64>() / seqs.len().max(1) as f64,
        notes: format!(
            "sag-learn {}: {} sequences skipped, |J| {}, |S| {:?}{chosen}, still stretches joined {:?}, {} restarts, sweeps run {:?}, anneal t0 {} decay {} t_min {}",
            env!("CARGO_PKG_VERSION"),
            skipped.len(),
            cfg.joint_subtasks,
            actions,
            cfg.merge_still,
            cfg.restarts,
            sweeps,
            cfg.anneal.t0,
            cfg.anneal.decay,
            cfg.anneal.t_min
        ),
    };
    Ok(Learned {
        grammar,
        parses,
        groundings,
        skipped,
        sweeps,
        log_posterior: total,
        agreement,
        restart_log_posteriors,
        sizes,
    })
}
