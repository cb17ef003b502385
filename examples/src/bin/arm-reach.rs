//! Drives Baxter's right arm through a sequence of hand targets around a
//! standing human with the collision-aware controller of eq. 13
//! (`sag-control`), and draws the motion from the side and from above as an
//! SVG, so that a person can see the arm go around the body.
//!
//! ```text
//! cargo run --release -p sag-examples --bin arm-reach -- [OUT.svg]
//! ```
#![allow(clippy::print_stdout)]

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;

use glam::DVec3;
use sag_control::{ArmSolver, ClarabelSqp, Mode, Request, Scene, Settings};
use sag_kinematics::Baxter;
use sag_kinematics::geometry::{Capsule, DisabledPairs, HumanPoints};

const DT: f64 = 0.05;
const REST: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

/// A person standing 1.0 m in front of Baxter, slightly to its right, arms down.
fn human() -> HumanPoints {
    let p = |x: f64, y: f64, z: f64| DVec3::new(1.0 + x, -0.25 + y, z);
    HumanPoints {
        pelvis: p(0.0, 0.0, -0.1),
        chest: p(0.0, 0.0, 0.45),
        head: p(0.0, 0.0, 0.68),
        shoulders: [p(0.0, 0.18, 0.42), p(0.0, -0.18, 0.42)],
        elbows: [p(0.02, 0.2, 0.13), p(0.02, -0.2, 0.13)],
        wrists: [p(0.05, 0.2, -0.12), p(0.05, -0.2, -0.12)],
        hands: [p(0.06, 0.2, -0.2), p(0.06, -0.2, -0.2)],
    }
}

struct Frame {
    arm: Vec<Capsule>,
    hand: DVec3,
}

fn run(out: &PathBuf) -> Result<(), String> {
    let b = Baxter::load().map_err(|e| e.to_string())?;
    let human = human();
    let all = b.capsules(&REST, &REST).map_err(|e| e.to_string())?;
    let scene = Scene::for_arm(
        &all,
        &b.right_capsules,
        &DisabledPairs::baxter().map_err(|e| e.to_string())?,
        human.capsules(),
    );
    // Targets around the person: in front of the chest, at the person's
    // side, over the shoulder, at the other side (the arm must pass in front
    // of the body to get there), and back in front, lower.
    let h = human.chest;
    // Targets 0.45 m from the person's trunk axis (the hand's capsule, the
    // trunk's and the safety distance need about 0.4 m).
    let targets = [
        h + DVec3::new(-0.45, 0.0, 0.0),
        h + DVec3::new(-0.1, -0.45, 0.0),
        h + DVec3::new(-0.25, -0.15, 0.45),
        h + DVec3::new(-0.15, 0.45, 0.05),
        h + DVec3::new(-0.45, 0.0, -0.2),
    ];
    let mut solver = ClarabelSqp::new(Settings::default());
    let mut q = REST.to_vec();
    let mut frames = Vec::new();
    let mut min_clearance = f64::INFINITY;
    for (k, t) in targets.iter().enumerate() {
        let mut reached = f64::INFINITY;
        for _ in 0..60 {
            let req = Request {
                chain: &b.right,
                arm: &b.right_capsules,
                previous: &q,
                desired: &REST,
                measured: None,
                other: None,
                hand_target: Some(*t),
                weights: Mode::HandMoving.weights(),
                dt: DT,
            };
            let cmd = solver.solve(&req, &scene);
            q = cmd.q;
            min_clearance = min_clearance.min(cmd.clearance);
            let hand = b.right.tip_position(&q).map_err(|e| e.to_string())?;
            frames.push(Frame {
                arm: b
                    .right_capsules
                    .place(&b.right, &q, &mut Vec::new())
                    .map_err(|e| e.to_string())?
                    .into_iter()
                    .map(|p| p.capsule)
                    .collect(),
                hand,
            });
            reached = (hand - *t).length();
            if reached < 0.01 {
                break;
            }
        }
        println!(
            "target {}: hand {:.3} m from it after {} steps",
            k + 1,
            reached,
            frames.len()
        );
    }
    println!(
        "smallest clearance to body, other arm and person: {min_clearance:.3} m (required {:.3} m)",
        Settings::default().d_safe
    );
    std::fs::write(out, svg(&frames, &scene.robot, &scene.human, &targets))
        .map_err(|e| format!("{}: {e}", out.display()))?;
    println!("drawing written to {}", out.display());
    Ok(())
}

/// A view: its title, horizontal offset, and projection of a point.
type View = (&'static str, f64, fn(DVec3) -> (f64, f64));

/// Side view (x forward, z up) on the left, top view (x forward, y left) on the right.
fn svg(frames: &[Frame], robot: &[Capsule], human: &[Capsule], targets: &[DVec3]) -> String {
    let scale = 260.0;
    let views: [View; 2] = [
        ("side view (x forward, z up)", 0.0, |p| (p.x, -p.z)),
        ("top view (x forward, y left)", 520.0, |p| (p.x, -p.y)),
    ];
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="1040" height="560" viewBox="0 0 1040 560" font-family="Helvetica" font-size="13">"#
    );
    let _ = writeln!(s, r#"<rect width="1040" height="560" fill="white"/>"#);
    for (title, ox, project) in views {
        let to = |p: DVec3| {
            let (u, v) = project(p);
            (ox + 130.0 + u * scale, 300.0 + v * scale)
        };
        let _ = writeln!(s, r#"<text x="{}" y="24">{title}</text>"#, ox + 20.0);
        let cap = |s: &mut String, c: &Capsule, colour: &str, opacity: f64| {
            let (a, b) = (to(c.a), to(c.b));
            let _ = writeln!(
                s,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{colour}" stroke-opacity="{opacity}" stroke-width="{:.1}" stroke-linecap="round"/>"#,
                a.0,
                a.1,
                b.0,
                b.1,
                2.0 * c.radius * scale
            );
        };
        for c in robot {
            cap(&mut s, c, "#9bb7d4", 0.8);
        }
        for c in human {
            cap(&mut s, c, "#e3a36f", 0.8);
        }
        for (i, f) in frames.iter().enumerate() {
            if i % 6 == 0 || i + 1 == frames.len() {
                for c in &f.arm {
                    cap(&mut s, c, "#1f4e79", 0.12);
                }
            }
        }
        let path: Vec<String> = frames
            .iter()
            .map(|f| {
                let p = to(f.hand);
                format!("{:.1},{:.1}", p.0, p.1)
            })
            .collect();
        let _ = writeln!(
            s,
            r##"<polyline points="{}" fill="none" stroke="#c00000" stroke-width="2"/>"##,
            path.join(" ")
        );
        for (k, t) in targets.iter().enumerate() {
            let p = to(*t);
            let _ = writeln!(
                s,
                r##"<circle cx="{:.1}" cy="{:.1}" r="5" fill="none" stroke="#c00000" stroke-width="2"/><text x="{:.1}" y="{:.1}" fill="#c00000">{}</text>"##,
                p.0,
                p.1,
                p.0 + 7.0,
                p.1 - 7.0,
                k + 1
            );
        }
    }
    let _ = writeln!(
        s,
        r##"<text x="20" y="540">Baxter (blue: body and left arm; dark blue: right arm every 0.3 s), the person (orange), the hand's path (red) through targets 1-5.</text>"##
    );
    s.push_str("</svg>\n");
    s
}

fn main() -> ExitCode {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("arm_reach.svg"));
    match run(&out) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("arm-reach: {e}");
            ExitCode::FAILURE
        }
    }
}
