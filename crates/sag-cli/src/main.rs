//! `sag`: the command-line front end of the sag workspace.
//!
//! Today: `sag synth` (the synthetic corpus), `sag convert` (SBU and NTU
//! RGB+D into our format), `sag inspect` (what is in a recording, and its
//! motion grounding), `sag learn` (a grammar from recordings) and `sag show`
//! (a grammar's summary and drawing), `sag replay` (the simulated Baxter
//! copying agent 2 of a recording behind the safety decorators) and `sag
//! run` (Alg. 1: the simulated Baxter interacting with a recorded human
//! under a learned grammar) and `sag eval` (the paper's Experiment 1).
//!
//! Depends on: the data and grammar crates, `sag-sim` (and through it the
//! robot crates), `clap`, `indicatif`.
//! It is a front end: the work is in the libraries.

/// `println!` that ends the program quietly, with success, when standard
/// output has been closed (`sag show g.json | head -3`), as ripgrep does,
/// instead of panicking with "failed printing to stdout".
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::emit(&format!($($arg)*))
    };
}

mod eval;
mod grammar;
mod inspect;
mod recognize;
mod replay;
mod run;

/// Writes one line to standard output; a closed pipe ends the program.
pub(crate) fn emit(line: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}") {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("sag: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use sag_skeleton::{Sequence, datasets, format};
use sag_synth::{Category, SynthConfig};

#[derive(Parser)]
#[command(
    name = "sag",
    version,
    about = "Social affordance grammar: learn human-human interactions, replay them on a robot",
    long_about = "sag works with recordings of two people interacting (agent 1 stays human, agent 2 is the \
                  one a robot will replace).\n\nStart with `sag synth --out corpus/` to generate the synthetic \
                  corpus, or `sag convert --from sbu DATASET/ --out data/` to bring in real recordings, then \
                  `sag inspect data/` to see what is in them."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate synthetic two-person interactions (the paper's Table I by default).
    #[command(
        long_about = "Generate synthetic two-person interactions with ground-truth phase labels.\n\n\
        With no --category, every category and scenario of the paper's Table I is generated with its \
        instance count (224 sequences). Scenarios: 1 both stand; 2 agent 1 stands, agent 2 approaches; \
        3 agent 1 sits, agent 2 stands nearby; 4 agent 1 sits, agent 2 approaches. For pull-up: 1 agent 1 \
        on the floor; 2 in a chair; 3 in a chair while agent 2 approaches. Output files are named \
        CATEGORY-sSCENARIO-INDEX.sagseq; the same seed always gives the same files."
    )]
    Synth {
        /// Only this category.
        #[arg(long, value_enum)]
        category: Option<CategoryArg>,
        /// Only this scenario (needs --category).
        #[arg(long, requires = "category")]
        scenario: Option<u8>,
        /// Instances per scenario, instead of Table I's counts.
        #[arg(long)]
        count: Option<usize>,
        /// Random seed; the output depends on nothing else.
        #[arg(long, default_value_t = 2017)]
        seed: u64,
        /// Skip the Kinect-like noise, dropouts and inferred joints (ground-truth skeletons).
        #[arg(long)]
        clean: bool,
        /// Write the small sample committed in fixtures/synth (instance 0 of every scenario, seed 2017).
        #[arg(long, conflicts_with_all = ["category", "scenario", "count", "seed", "clean"])]
        sample: bool,
        /// Output folder (created if needed).
        #[arg(long)]
        out: PathBuf,
    },
    /// Convert SBU or NTU RGB+D recordings into sag's own format.
    Convert {
        /// The dataset format of the input.
        #[arg(long, value_enum)]
        from: Source,
        /// A file, or a folder searched recursively.
        input: PathBuf,
        /// Output folder (created if needed).
        #[arg(long)]
        out: PathBuf,
    },
    /// Summarise recordings: frames, joints, tracking, bone lengths and motion grounding.
    #[command(
        long_about = "Summarise recordings in any format sag reads (.sagseq, SBU skeleton_pos.txt, \
        NTU .skeleton; folders are searched recursively): frames, frame rate, duration, joints present, \
        share of untracked joint-frames, bone-length spread, and a grounding summary (range of the eight \
        Baxter-mapped arm angles of each agent, closest approach of each pair of hands, base distance and \
        facing at the first and last frame). Exits non-zero with the error on a file it cannot read."
    )]
    Inspect {
        /// Files or folders.
        #[arg(required = true)]
        paths: Vec<PathBuf>,
        /// One JSON object per sequence instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Learn the social affordance grammar (ST-AOG) of one interaction category.
    #[command(
        long_about = "Learn the grammar of one interaction category from a folder of recordings         (.sagseq, SBU skeleton_pos.txt or NTU .skeleton; searched recursively), without labels:         turning-point intervals, Gibbs sampling with simulated annealing of the atomic actions of         each agent and then of the joint sub-tasks, and the construction of the ST-AOG (Sec. VI of         the paper). Only recordings of --category are used. The grammar is written as JSON;         `sag show` summarises and draws it."
    )]
    Learn {
        /// The category: one of the paper's five (shake-hands, high-five, pull-up, wave-hands,
        /// hand-over; SBU shaking hands and NTU A058 are shake-hands, SBU exchanging and
        /// NTU A056 hand-over), or another dataset class by its name.
        /// Repeat it (or separate names by commas), or give `all`, to learn several
        /// categories in parallel; --out is then a folder.
        #[arg(long, required = true, value_delimiter = ',')]
        category: Vec<String>,
        /// Folders of recordings (one or more).
        #[arg(long, required = true, num_args = 1..)]
        data: Vec<PathBuf>,
        /// Output grammar file (JSON); with several categories, a folder that
        /// receives one CATEGORY.json each.
        #[arg(long)]
        out: PathBuf,
        /// Size of the joint sub-task dictionary.
        #[arg(long, default_value_t = sag_learn::LearnConfig::default().joint_subtasks)]
        joint_subtasks: usize,
        /// Size of each agent's atomic-action dictionary, or `auto` (the default):
        /// each agent's size chosen from 5, 8, 12 and 16 by a Bayesian information
        /// criterion on the parse learned at each, walking up the sizes while it
        /// falls (the atomic-action stages of two to four sizes instead of one).
        /// From the training splits Wave Hands gets 12 and waves back far more
        /// often than at 5, Hand Over keeps 5; from more recordings every
        /// interaction keeps more (docs/evaluation.md). With --recognizer the
        /// default is 5 for every grammar, and `auto` is refused: grammars of
        /// more labels explain any motion better, so the recogniser compares
        /// grammars of one size.
        #[arg(long, value_parser = parse_actions)]
        actions: Option<Actions>,
        /// Most Gibbs sweeps per chain.
        #[arg(long, default_value_t = sag_learn::LearnConfig::default().sweeps)]
        sweeps: usize,
        /// Independent restarts per stage (the best posterior wins).
        #[arg(long, default_value_t = sag_learn::LearnConfig::default().restarts)]
        restarts: usize,
        /// Random seed; the same seed and data give the same grammar.
        #[arg(long, default_value_t = sag_learn::LearnConfig::default().seed)]
        seed: u64,
        /// After learning, say how stable the result is: how many restarts of the
        /// joint sub-task stage bundle each relation attribute.
        #[arg(long)]
        report: bool,
        /// Shortest joint sub-task interval proposed from turning points, seconds.
        #[arg(long, default_value_t = sag_learn::LearnConfig::default().subtask_seconds.0)]
        subtask_seconds: f64,
        /// Agents (1, 2, or 1,2) whose still stretches are one interval proposal: where
        /// neither hand leaves 0.2 m of where it was, the turning points' cuts are joined, so
        /// that a wait is one atomic action rather than two alternating labels. With agent 2,
        /// the robot waved back in Wave Hands more often over twelve seeds, but within the
        /// seed-to-seed variation, as were its changes elsewhere (docs/evaluation.md).
        #[arg(long, value_delimiter = ',', value_parser = clap::value_parser!(u8).range(1..=2))]
        merge_still: Vec<u8>,
        /// With several categories: also learn the background grammar ("none of these",
        /// none.json) and fit the interaction recogniser's temperature by two-fold
        /// cross-validation (recognizer.json), so that `sag recognize --grammars OUT` works.
        #[arg(long)]
        recognizer: bool,
        /// With --recognizer: fit the background's bias too, on the training recordings
        /// scored with their own interaction's grammar left out, so that "none of these" is
        /// calibrated for people doing none of the interactions as often as its prior says
        /// (one in as many options as there are). More "none" answers, fewer right ones.
        #[arg(long, requires = "recognizer")]
        calibrate_none: bool,
        /// With --recognizer: fit a weight of each track of evidence too (agent 1's
        /// actions, agent 2's, the pair's joint sub-tasks; agent 1's fixed at 1), so that
        /// each has its own temperature. With the terms' spread fitted, no better on SBU
        /// and worse on the synthetic corpus's other scenarios (docs/evaluation.md).
        #[arg(long, requires = "recognizer")]
        weigh_tracks: bool,
        /// With --recognizer: no descriptor (descriptor.json), the grammars' evidence alone.
        /// By default a descriptor, a logistic regression over summaries of both people's
        /// arms, head, legs and relations so far, is learned with the grammars and weighed as
        /// a fourth track (docs/evaluation.md).
        #[arg(long, requires = "recognizer")]
        no_descriptor: bool,
    },
    /// Recognise which interaction each recording's first person is starting.
    #[command(
        long_about = "Recognise the interaction of each recording (any format sag reads; folders are \
        searched recursively) from its agent 1's motion as it unfolds, and agent 2's when the \
        recording has one: an online posterior over the grammars of --grammars (every *.json; \
        the one of category none, from `sag learn --recognizer`, is the \"none of these\" option), \
        tempered by its recognizer.json. Prints per file the answer and the leader at 10, 25, 50, \
        75 and 100 % of the recording; --json prints one object per file per line (file, truth, \
        recognized, probabilities, timeline)."
    )]
    Recognize {
        /// Folder of grammars (`sag learn --category all --recognizer --out DIR`).
        #[arg(long)]
        grammars: PathBuf,
        /// One JSON object per file per line (docs/formats.md).
        #[arg(long)]
        json: bool,
        /// Recordings or folders.
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Summarise a learned grammar and draw it (DOT, and SVG/PNG through Graphviz).
    Show {
        /// A grammar file from `sag learn`.
        grammar: PathBuf,
        /// Write the graph in Graphviz DOT.
        #[arg(long)]
        dot: Option<PathBuf>,
        /// Render the graph to SVG (needs Graphviz's `dot`).
        #[arg(long)]
        svg: Option<PathBuf>,
        /// Render the graph to PNG (needs Graphviz's `dot`).
        #[arg(long)]
        png: Option<PathBuf>,
    },
    /// Drive the simulated Baxter with agent 2's own grounded arm angles and base pose,
    /// through the eq. 13 controller behind the safety decorators, with agent 1 as the
    /// human; write the recording, a still, an animation and a summary.
    #[command(
        long_about = "Drive the simulated Baxter (sag-sim) with agent 2's own grounded arm angles \
                      and base pose through the eq. 13 controller in motion-mimicking mode, behind \
                      the joint position and velocity limiters, the collision guard and the \
                      watchdog, with agent 1 replayed as the human. Writes DIR/recording.jsonl, \
                      DIR/summary.json, DIR/run.svg and DIR/run.gif (docs/formats.md). The \
                      best case an evaluation compares against: the robot copying the recorded \
                      second person."
    )]
    Replay {
        /// A recording (.sagseq, SBU skeleton_pos.txt or NTU .skeleton).
        file: PathBuf,
        /// Output folder (created).
        #[arg(long)]
        out: PathBuf,
        /// Stall the skeleton stream at this time, seconds from the start.
        #[arg(long)]
        stall_at: Option<f64>,
        /// How long the stall lasts, seconds.
        #[arg(long, default_value_t = 1.0, requires = "stall_at")]
        stall_for: f64,
    },
    /// Run the robot under a learned grammar against a recorded human
    /// (Alg. 1 in the simulated Baxter)
    #[command(
        long_about = "Runs Alg. 1 of the paper: agent 1 of the recording is the human, the \
                      simulated Baxter (behind the joint limiters, the collision guard and the \
                      watchdog) is agent 2. Each decision recognises the human's atomic action, \
                      samples a robot status for every compatible (joint sub-task, robot action) \
                      pair, and executes the pair of highest posterior through eq. 13. The robot \
                      starts where the recording's agent 2 starts (or 1.2 m in front of the \
                      human). Writes DIR/recording.jsonl (with each decision's choice), \
                      DIR/summary.json (contact, cup taken, joint-angle difference, clearance, \
                      decision times), DIR/run.svg and DIR/run.gif (docs/formats.md)."
    )]
    Run {
        /// The grammar (`sag learn`'s output).
        #[arg(long, required_unless_present = "grammars")]
        grammar: Option<PathBuf>,
        /// Instead of --grammar, a folder of grammars (`sag learn --category all
        /// --recognizer`): the robot holds a neutral pose until one interaction's probability
        /// reaches --threshold, acts on it, and changes its mind when another's does (the
        /// simulator's backend only).
        #[arg(long, conflicts_with = "grammar")]
        grammars: Option<PathBuf>,
        /// With --grammars: the probability at which an interaction is acted on.
        #[arg(long, default_value_t = 0.5)]
        threshold: f64,
        /// The recording whose agent 1 is the human (.sagseq, SBU or NTU);
        /// the simulator's backend only.
        #[arg(long, required_if_eq("backend", "sim"))]
        human: Option<PathBuf>,
        /// Where the robot is: `sim` (the simulated Baxter against the
        /// recording) or `ros` (a Baxter and a Kinect over ROS 1; needs a
        /// build with `--features ros`).
        #[arg(long, value_enum, default_value_t = run::Backend::Sim)]
        backend: run::Backend,
        /// The ROS master (`ros` backend; default: ROS_MASTER_URI, else
        /// http://localhost:11311).
        #[arg(long)]
        master: Option<String>,
        /// Seconds to run (`ros` backend).
        #[arg(long, default_value_t = 60.0)]
        duration: f64,
        /// Output folder (created).
        #[arg(long)]
        out: PathBuf,
        /// Decisions per second (the paper: 5); at most the control rate.
        #[arg(long, default_value_t = 5.0)]
        rate: f64,
        /// Control ticks per second: eq. 13 for the decided pair, and the
        /// commands to the robot.
        #[arg(long, default_value_t = 20.0)]
        control_rate: f64,
        /// Seed of the status sampler.
        #[arg(long, default_value_t = 2017)]
        seed: u64,
        /// Robot statuses sampled per compatible pair.
        #[arg(long, default_value_t = sag_infer::InferenceConfig::default().samples)]
        samples: usize,
        /// How the robot's candidate actions are scored on the statuses drawn for them:
        /// `typicality` (their log-likelihood plus the action's entropy, so that an action
        /// fitted on many still intervals does not outbid a wave whatever the person does) or
        /// `likelihood` (the paper's posterior as written).
        #[arg(long, value_enum, default_value_t = run::RobotMotion::Typicality)]
        robot_motion: run::RobotMotion,
        /// How a new robot action's final state is drawn: `terms` (from its final terms alone,
        /// as Sec. VII-B reads) or `from-start` (given where the arm is, from the action's final
        /// and change terms together, so that a static action begun here stays here and a raise
        /// raises from here: the robot waved back in Wave Hands far more often over twelve
        /// seeds, docs/evaluation.md).
        #[arg(long, value_enum, default_value_t = run::FinalState::Terms)]
        final_state: run::FinalState,
    },
    /// The paper's Experiment 1: every method trained and run in the simulator, scored like Table II.
    #[command(
        long_about = "Trains every method (sag, replay, static-mean, mean-trajectory, copy-human) on the training \
        recordings of each interaction and runs it against agent 1 of every test recording in the simulated \
        Baxter behind the safety decorators; scores each run by the mean joint-angle difference to the recorded \
        agent 2, whether it reached the purpose agent 2 reached, jerk, clearance, limiter interventions and \
        decision times. Without --train/--test: the synthetic corpus at --seed, Sec. VIII's split (3/4 of \
        scenario 1, scenario 2 for Wave Hands, to train; every other recording to test). With them: two folders \
        of recordings (any format `sag inspect` reads), grouped by their category. Writes results.json, \
        results.csv and table.md into --out."
    )]
    Eval {
        /// Output folder (created).
        #[arg(long)]
        out: PathBuf,
        /// Only these categories (repeat for several; synthetic: shake-hands, high-five, pull-up, wave-hands, hand-over).
        #[arg(long)]
        category: Vec<String>,
        /// Folders of training recordings (needs --test).
        #[arg(long, num_args = 1.., requires = "test")]
        train: Vec<PathBuf>,
        /// Folders of test recordings (needs --train).
        #[arg(long, num_args = 1.., requires = "train")]
        test: Vec<PathBuf>,
        /// At most this many test recordings per category, spread over the list.
        #[arg(long)]
        limit: Option<usize>,
        /// Seed of the corpus, the learner and the samplers.
        #[arg(long, default_value_t = 2017)]
        seed: u64,
        /// Keep every run's recording under OUT/runs.
        #[arg(long)]
        keep_runs: bool,
        /// Measure recognising the interaction instead: grammars of every category (and the
        /// background) from the training recordings, accuracy against the fraction of each
        /// test recording observed (10, 25, 50, 75, 100 %), confusion matrices and
        /// reliability (recognition.json, recognition.md, recognition.svg).
        #[arg(long, conflicts_with = "keep_runs")]
        recognize: bool,
        /// With --recognize: fit the background's bias too (as `sag learn --recognizer
        /// --calibrate-none`).
        #[arg(long, requires = "recognize")]
        calibrate_none: bool,
        /// With --recognize: fit the tracks' weights too (as `sag learn --recognizer
        /// --weigh-tracks`).
        #[arg(long, requires = "recognize")]
        weigh_tracks: bool,
        /// With --recognize: no descriptor (as `sag learn --recognizer --no-descriptor`).
        #[arg(long, requires = "recognize")]
        no_descriptor: bool,
    },
}

#[derive(Clone, Copy, ValueEnum)]
enum Source {
    /// SBU Kinect Interaction (`skeleton_pos.txt` in `<set>/<class>/<seq>/`)
    Sbu,
    /// NTU RGB+D (.skeleton)
    Ntu,
}

#[derive(Clone, Copy, ValueEnum)]
enum CategoryArg {
    ShakeHands,
    HighFive,
    PullUp,
    WaveHands,
    HandOver,
}

impl From<CategoryArg> for Category {
    fn from(c: CategoryArg) -> Category {
        match c {
            CategoryArg::ShakeHands => Category::ShakeHands,
            CategoryArg::HighFive => Category::HighFive,
            CategoryArg::PullUp => Category::PullUp,
            CategoryArg::WaveHands => Category::WaveHands,
            CategoryArg::HandOver => Category::HandOver,
        }
    }
}

type Result<T> = std::result::Result<T, String>;

/// `sag learn --actions`: a size, or `auto`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Actions {
    Fixed(usize),
    Auto,
}

/// The dictionary sizes of `sag learn`: chosen by default, 5 for every
/// grammar with `--recognizer` (where `auto` is refused).
fn learn_sizes(actions: Option<Actions>, recognizer: bool) -> Result<sag_learn::ActionSizes> {
    match (actions, recognizer) {
        (Some(Actions::Fixed(k)), _) => Ok(sag_learn::ActionSizes::Fixed([k, k])),
        (Some(Actions::Auto), true) => Err(
            "--actions auto and --recognizer: the recogniser compares grammars of one size (a grammar of more labels explains any motion better); give a size, or leave --actions out for 5"
                .into(),
        ),
        (None, true) => Ok(sag_learn::ActionSizes::Fixed(
            sag_eval::recognition::RECOGNITION_SIZES,
        )),
        (Some(Actions::Auto) | None, false) => Ok(sag_learn::ActionSizes::default()),
    }
}

fn parse_actions(s: &str) -> std::result::Result<Actions, String> {
    if s == "auto" {
        return Ok(Actions::Auto);
    }
    match s.parse::<usize>() {
        Ok(k) if k >= 2 => Ok(Actions::Fixed(k)),
        _ => Err(format!("{s:?}: a number of labels (at least 2) or auto")),
    }
}

fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))
}

fn file_name_of(seq: &Sequence) -> String {
    let safe: String = seq
        .meta
        .name
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{safe}.{}", format::EXTENSION)
}

fn write_all(seqs: &[Sequence], out: &Path) -> Result<usize> {
    create_dir(out)?;
    let mut bytes = 0;
    for s in seqs {
        let path = out.join(file_name_of(s));
        format::write_file(&path, s).map_err(|e| e.to_string())?;
        bytes += std::fs::metadata(&path)
            .map(|m| m.len() as usize)
            .unwrap_or(0);
    }
    Ok(bytes)
}

fn synth(
    category: Option<Category>,
    scenario: Option<u8>,
    count: Option<usize>,
    seed: u64,
    clean: bool,
    sample: bool,
    out: &Path,
) -> Result<()> {
    let cfg = {
        let mut value = SynthConfig::default();
        value.kinect = if clean {
            None
        } else {
            SynthConfig::default().kinect
        };
        value
    };
    let seqs = if sample {
        sag_synth::sample(&cfg).map_err(|e| e.to_string())?
    } else {
        let mut plan = Vec::new();
        for (c, s, n) in sag_synth::table1() {
            if category.is_some_and(|k| k != c) || scenario.is_some_and(|k| k != s) {
                continue;
            }
            plan.push((c, s, count.unwrap_or(n)));
        }
        // A scenario with no instances in Table I (or none at all): generate
        // it when asked by name; `generate` refuses scenarios that do not exist.
        if let (Some(c), Some(s)) = (category, scenario)
            && plan.is_empty()
        {
            plan.push((c, s, count.unwrap_or(1)));
        }
        let mut v = Vec::new();
        for (c, s, n) in plan {
            for i in 0..n {
                v.push(sag_synth::generate(c, s, i, seed, &cfg).map_err(|e| e.to_string())?);
            }
        }
        v
    };
    let bytes = write_all(&seqs, out)?;
    let frames: usize = seqs.iter().map(Sequence::len).sum();
    say!(
        "wrote {} sequences ({frames} frames, {:.1} MB) to {}",
        seqs.len(),
        bytes as f64 / 1e6,
        out.display()
    );
    Ok(())
}

fn convert(from: Source, input: &Path, out: &Path) -> Result<()> {
    let seqs = match from {
        Source::Sbu => datasets::sbu::read(input).map_err(|e| e.to_string())?,
        Source::Ntu => {
            let files = if input.is_dir() {
                inspect::find(input)?
                    .into_iter()
                    .filter(|p| p.extension().is_some_and(|e| e == "skeleton"))
                    .collect()
            } else {
                vec![input.to_path_buf()]
            };
            files
                .iter()
                .map(|f| datasets::ntu::read_file(f))
                .collect::<std::result::Result<Vec<_>, _>>()
                .map_err(|e| e.to_string())?
        }
    };
    if seqs.is_empty() {
        return Err(format!("{}: no recordings found", input.display()));
    }
    let bytes = write_all(&seqs, out)?;
    say!(
        "converted {} sequences ({:.1} MB) into {}",
        seqs.len(),
        bytes as f64 / 1e6,
        out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Synth {
            category,
            scenario,
            count,
            seed,
            clean,
            sample,
            out,
        } => synth(
            category.map(Into::into),
            scenario,
            count,
            seed,
            clean,
            sample,
            &out,
        ),
        Command::Convert { from, input, out } => convert(from, &input, &out),
        Command::Inspect { paths, json } => inspect::run(&paths, json),
        Command::Learn {
            category,
            data,
            out,
            joint_subtasks,
            actions,
            sweeps,
            restarts,
            seed,
            report,
            subtask_seconds,
            merge_still,
            recognizer,
            calibrate_none,
            weigh_tracks,
            no_descriptor,
        } => match learn_sizes(actions, recognizer) {
            Err(e) => Err(e),
            Ok(sizes) => {
                let cfg = {
                    let mut value = sag_learn::LearnConfig::default();
                    value.joint_subtasks = joint_subtasks;
                    value.actions = sizes;
                    value.sweeps = sweeps;
                    value.restarts = restarts;
                    value.seed = seed;
                    value.subtask_seconds = (subtask_seconds, subtask_seconds * 5.0 / 6.0);
                    value.merge_still = [merge_still.contains(&1), merge_still.contains(&2)];
                    value
                };
                let recognizer = recognizer.then_some(
                    sag_eval::recognition::Calibrate::new(weigh_tracks, calibrate_none)
                        .without_descriptor(no_descriptor),
                );
                grammar::learn(&category, &data, &out, &cfg, report, recognizer)
            }
        },
        Command::Recognize {
            grammars,
            json,
            files,
        } => recognize::recognize(&grammars, &files, json),
        Command::Show {
            grammar,
            dot,
            svg,
            png,
        } => grammar::show(&grammar, dot.as_deref(), svg.as_deref(), png.as_deref()),
        Command::Replay {
            file,
            out,
            stall_at,
            stall_for,
        } => replay::run(&file, &out, stall_at.map(|a| (a, stall_for))),
        Command::Run {
            grammar,
            grammars,
            threshold,
            human,
            backend,
            master,
            duration,
            out,
            rate,
            control_rate,
            seed,
            samples,
            robot_motion,
            final_state,
        } => run::run(
            match (&grammar, &grammars) {
                (_, Some(dir)) => run::Which::Choose(dir, threshold),
                (Some(g), None) => run::Which::One(g),
                (None, None) => run::Which::None,
            },
            &run::Where {
                backend,
                human,
                master,
                duration,
            },
            &out,
            [rate, control_rate],
            run::Sampling {
                seed,
                samples,
                robot_motion,
                final_state,
            },
        ),
        Command::Eval {
            out,
            category,
            train,
            test,
            limit,
            seed,
            keep_runs,
            recognize,
            calibrate_none,
            weigh_tracks,
            no_descriptor,
        } => (|| {
            let data = match (train.is_empty(), test.is_empty()) {
                (false, false) => eval::Data::Folders {
                    train,
                    test,
                    categories: category,
                },
                _ if category.is_empty() => eval::Data::Synthetic(Category::ALL.to_vec()),
                _ => eval::Data::Synthetic(
                    category
                        .iter()
                        .map(|c| {
                            Category::from_name(c)
                                .ok_or_else(|| format!("no synthetic category {c:?}"))
                        })
                        .collect::<Result<_>>()?,
                ),
            };
            if recognize {
                eval::recognize(
                    data,
                    limit,
                    seed,
                    sag_eval::recognition::Calibrate::new(weigh_tracks, calibrate_none)
                        .without_descriptor(no_descriptor),
                    &out,
                )
            } else {
                eval::eval(data, limit, seed, &out, keep_runs)
            }
        })(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sag: {e}");
            ExitCode::FAILURE
        }
    }
}
