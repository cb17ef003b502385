//! `sag run`: Alg. 1 under a learned grammar against a recorded human, in
//! the simulated Baxter behind the safety decorators.

use std::path::Path;

use sag_aog::Grammar;
use sag_run::{RunOptions, run_in_sim, write_outputs};

pub(crate) fn run(
    grammar: &Path,
    human: &Path,
    out: &Path,
    [rate, control_rate]: [f64; 2],
    seed: u64,
    samples: usize,
) -> Result<(), String> {
    if !(control_rate > 0.0) || !control_rate.is_finite() || control_rate > 1000.0 {
        return Err("--control-rate must be a number of ticks per second in (0, 1000]".into());
    }
    if !(rate > 0.0) || !rate.is_finite() || rate > control_rate {
        return Err(format!(
            "--rate must be a positive number of decisions per second, at most --control-rate ({control_rate})"
        ));
    }
    if samples == 0 {
        return Err("--samples must be at least 1".into());
    }
    let g = Grammar::read_file(grammar).map_err(|e| e.to_string())?;
    let seq = sag_skeleton::read_any(human).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut opts = RunOptions::default();
    opts.seed = seed;
    opts.runner.rate = rate;
    opts.runner.inference.period = 1.0 / control_rate;
    opts.runner.inference.samples = samples;
    let r = run_in_sim(&g, &seq, &opts, out).map_err(|e| e.to_string())?;
    write_outputs(&r.steps, opts.runner.inference.period, &r.summary, out)
        .map_err(|e| e.to_string())?;
    let s = &r.summary;
    say!(
        "{} under the {} grammar: {} decisions at {} per second over {:.2} s",
        human.display(),
        s.category,
        s.decisions,
        s.rate,
        s.duration
    );
    for line in s.outcome() {
        say!("{line}");
    }
    say!(
        "wrote {}/recording.jsonl, summary.json, run.svg, run.gif",
        out.display()
    );
    Ok(())
}
