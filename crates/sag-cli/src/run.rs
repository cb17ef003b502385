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
    match s.contact {
        Some(c) => say!(
            "contact ({}): {} ({:.2} s in all, longest {:.2} s, closest {:.3} m)",
            s.contact_targets.join(", "),
            if c { "reached" } else { "not reached" },
            s.contact_seconds.unwrap_or(0.0),
            s.longest_contact_s.unwrap_or(0.0),
            s.min_target_distance.unwrap_or(f64::NAN)
        ),
        None => say!("the grammar has no approaching or holding: no contact to reach"),
    }
    if let Some(c) = s.cup_taken {
        say!("cup taken: {}", if c { "yes" } else { "no" });
    }
    if let Some(d) = s.mean_joint_angle_difference {
        say!(
            "mean joint-angle difference to agent 2 (s0, s1, e0, e1): {:.3} rad ({:.1} deg)",
            d,
            d.to_degrees()
        );
    }
    say!(
        "smallest clearance {:.3} m ({} ticks where the robot's own motion went below d_safe); \
         interventions: {} limit, {} collision, {} watchdog",
        s.min_clearance,
        s.robot_clearance_violations,
        s.limit_interventions,
        s.collision_interventions,
        s.watchdog_interventions
    );
    for n in &s.notes {
        say!("note: {n}");
    }
    for (why, n) in &s.holds {
        say!("held {n} time(s): {why}");
    }
    say!(
        "decision time: median {:.3} ms, 99th percentile {:.3} ms",
        s.step_time_median_s * 1e3,
        s.step_time_p99_s * 1e3
    );
    say!(
        "wrote {}/recording.jsonl, summary.json, run.svg, run.gif",
        out.display()
    );
    Ok(())
}
