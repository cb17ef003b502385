//! What the interaction examples share: learn a grammar from the training
//! split of the synthetic corpus (Sec. VIII), run Alg. 1 against a held-out
//! recording in the simulator, print the outcome, write the pictures.

use std::path::PathBuf;

use sag_learn::{LearnConfig, Silent, learn};
use sag_run::{RunOptions, RunSummary, run_in_sim, write_outputs};
use sag_synth::{Category, SAMPLE_SEED, SynthConfig, generate, protocol_split};

/// The command line of an interaction example.
#[derive(Debug, Clone, clap::Parser)]
pub struct Args {
    /// Which held-out test recording to run against (0 = the first).
    #[arg(long, default_value_t = 0)]
    pub test: usize,
    /// Where the recording, summary, still and GIF go.
    #[arg(long, default_value = "example-out")]
    pub out: PathBuf,
    /// The seed of the corpus, the learner and the sampler.
    #[arg(long, default_value_t = SAMPLE_SEED)]
    pub seed: u64,
}

/// Learns `category`'s grammar from its training split, runs it against
/// test recording `args.test` and writes everything into `args.out`.
/// Returns the summary.
pub fn interaction(category: Category, args: &Args) -> Result<RunSummary, String> {
    let cfg = SynthConfig::default();
    let (train, test) = protocol_split(category);
    let seqs = train
        .iter()
        .map(|&(c, s, i)| generate(c, s, i, args.seed, &cfg))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| e.to_string())?;
    let mut learn_cfg = LearnConfig::default();
    learn_cfg.seed = args.seed;
    let learned = learn(category.name(), &seqs, &learn_cfg, &Silent).map_err(|e| e.to_string())?;
    let &(c, s, i) = test
        .get(args.test)
        .ok_or_else(|| format!("{} has {} test recordings", category.name(), test.len()))?;
    let human = generate(c, s, i, args.seed, &cfg).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    learned
        .grammar
        .write_file(&args.out.join("grammar.json"))
        .map_err(|e| e.to_string())?;
    let mut opts = RunOptions::default();
    opts.seed = args.seed;
    let run = run_in_sim(&learned.grammar, &human, &opts, &args.out).map_err(|e| e.to_string())?;
    write_outputs(
        &run.steps,
        opts.runner.inference.period,
        &run.summary,
        &args.out,
    )
    .map_err(|e| e.to_string())?;
    Ok(run.summary)
}

/// The outcome in a few lines.
pub fn describe(s: &RunSummary) -> String {
    let mut out = format!(
        "{} against {}: {} decisions over {:.1} s\n",
        s.category, s.source, s.decisions, s.duration
    );
    out.push_str(&s.outcome().join("\n"));
    out
}

/// The `main` of an interaction example.
#[macro_export]
macro_rules! interaction_main {
    ($category:expr) => {
        fn main() -> std::process::ExitCode {
            use clap::Parser as _;
            let args = sag_examples::Args::parse();
            match sag_examples::interaction($category, &args) {
                Ok(s) => {
                    println!("{}", sag_examples::describe(&s));
                    println!(
                        "wrote {}/recording.jsonl, summary.json, run.svg, run.gif",
                        args.out.display()
                    );
                    std::process::ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    std::process::ExitCode::FAILURE
                }
            }
        }
    };
}
