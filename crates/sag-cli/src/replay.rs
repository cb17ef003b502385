//! `sag replay`.

use std::path::Path;

use sag_sim::replay::{ReplayOptions, replay};

pub(crate) fn run(file: &Path, out: &Path, stall: Option<(f64, f64)>) -> Result<(), String> {
    let seq = sag_skeleton::read_any(file).map_err(|e| e.to_string())?;
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut opts = ReplayOptions::default();
    if let Some((at, len)) = stall {
        if !(at >= 0.0) || !(len > 0.0) {
            return Err("--stall-at must be at least 0 and --stall-for positive".into());
        }
        opts.stalls.push((at, len));
    }
    let run = replay(&seq, &opts, out).map_err(|e| e.to_string())?;
    sag_run::write_outputs(&run.steps, opts.period, &run.summary, out)
        .map_err(|e| e.to_string())?;
    let s = &run.summary;
    say!(
        "{}: {} steps over {:.2} s",
        file.display(),
        s.steps,
        s.duration
    );
    match s.mean_joint_angle_difference {
        Some(d) => say!(
            "mean joint-angle difference to agent 2 (s0, s1, e0, e1): {:.3} rad ({:.1} deg)",
            d,
            d.to_degrees()
        ),
        None => say!("no agent 2: no joint-angle difference"),
    }
    say!(
        "smallest clearance {:.3} m; interventions: {} limit, {} collision, {} watchdog",
        s.min_clearance,
        s.limit_interventions,
        s.collision_interventions,
        s.watchdog_interventions
    );
    for st in &s.stalls_held {
        match st.held_after {
            Some(h) => say!(
                "stall at {:.2} s for {:.2} s: robot held {:.3} s after the last frame",
                st.at,
                st.duration,
                h
            ),
            None => say!(
                "stall at {:.2} s for {:.2} s: the robot did not stand still",
                st.at,
                st.duration
            ),
        }
    }
    say!(
        "wrote {}/recording.jsonl, summary.json, run.svg, run.gif",
        out.display()
    );
    Ok(())
}
