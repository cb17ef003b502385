//! Pictures of a run, without system dependencies: a still (SVG, side and
//! top views: the robot's capsules at a few moments, the human skeleton,
//! the cup and the hand paths) and an animation (GIF: tiny-skia rasterises,
//! gif encodes).

use std::fmt::Write as _;
use std::path::Path;

use glam::DVec3;
use sag_kinematics::{BasePose, Baxter};
use sag_skeleton::Joint;

use crate::SimError;
use crate::record::Step;

/// Bones of the human skeleton drawn: `(a, b, unless)` joins `a` and `b`
/// when both are seen, unless `unless` is (the fall-backs of 15-joint OpenNI
/// skeletons, which have no wrists, ankles, spine base or spine shoulder).
const BONES: [(Joint, Joint, Option<Joint>); 29] = [
    (Joint::SpineBase, Joint::SpineMid, None),
    (Joint::SpineMid, Joint::SpineShoulder, None),
    (Joint::SpineShoulder, Joint::Neck, None),
    (Joint::Neck, Joint::Head, None),
    (Joint::SpineShoulder, Joint::ShoulderLeft, None),
    (Joint::SpineShoulder, Joint::ShoulderRight, None),
    (Joint::Neck, Joint::ShoulderLeft, Some(Joint::SpineShoulder)),
    (
        Joint::Neck,
        Joint::ShoulderRight,
        Some(Joint::SpineShoulder),
    ),
    (Joint::SpineMid, Joint::Neck, Some(Joint::SpineShoulder)),
    (Joint::ShoulderLeft, Joint::ElbowLeft, None),
    (Joint::ElbowLeft, Joint::WristLeft, None),
    (Joint::WristLeft, Joint::HandLeft, None),
    (Joint::ElbowLeft, Joint::HandLeft, Some(Joint::WristLeft)),
    (Joint::ShoulderRight, Joint::ElbowRight, None),
    (Joint::ElbowRight, Joint::WristRight, None),
    (Joint::WristRight, Joint::HandRight, None),
    (Joint::ElbowRight, Joint::HandRight, Some(Joint::WristRight)),
    (Joint::SpineBase, Joint::HipLeft, None),
    (Joint::SpineBase, Joint::HipRight, None),
    (Joint::SpineMid, Joint::HipLeft, Some(Joint::SpineBase)),
    (Joint::SpineMid, Joint::HipRight, Some(Joint::SpineBase)),
    (Joint::HipLeft, Joint::KneeLeft, None),
    (Joint::KneeLeft, Joint::AnkleLeft, None),
    (Joint::AnkleLeft, Joint::FootLeft, None),
    (Joint::KneeLeft, Joint::FootLeft, Some(Joint::AnkleLeft)),
    (Joint::HipRight, Joint::KneeRight, None),
    (Joint::KneeRight, Joint::AnkleRight, None),
    (Joint::AnkleRight, Joint::FootRight, None),
    (Joint::KneeRight, Joint::FootRight, Some(Joint::AnkleRight)),
];

/// What one step looks like, in the world frame.
#[derive(Debug, Clone)]
struct Scene {
    robot: Vec<(DVec3, DVec3, f64)>,
    bones: Vec<(DVec3, DVec3)>,
    hands: [DVec3; 2],
    human_hands: Vec<DVec3>,
    cup: Option<DVec3>,
}

fn scene(b: &Baxter, s: &Step) -> Result<Scene, SimError> {
    let q = |names: &[String]| -> Vec<f64> {
        names
            .iter()
            .map(|n| s.robot.joints.get(n).copied().unwrap_or(0.0))
            .collect()
    };
    let (ql, qr) = (q(b.left.joint_names()), q(b.right.joint_names()));
    let base = BasePose {
        x: s.robot.base[0],
        y: s.robot.base[1],
        yaw: s.robot.base[2],
    };
    let world = base.to_pose(Baxter::BASE_HEIGHT);
    let robot = b
        .capsules(&ql, &qr)?
        .into_iter()
        .map(|c| (world.apply(c.a), world.apply(c.b), c.radius))
        .collect();
    let hands = [
        b.left.tip_position_world(&ql, &base, Baxter::BASE_HEIGHT)?,
        b.right
            .tip_position_world(&qr, &base, Baxter::BASE_HEIGHT)?,
    ];
    let p = |j: Joint| s.human.get(j.name()).map(|v| DVec3::from_array(*v));
    let bones = BONES
        .iter()
        .filter(|(_, _, unless)| unless.is_none_or(|u| p(u).is_none()))
        .filter_map(|&(a, c, _)| Some((p(a)?, p(c)?)))
        .collect();
    let human_hands = [Joint::HandLeft, Joint::HandRight]
        .into_iter()
        .filter_map(p)
        .collect();
    Ok(Scene {
        robot,
        bones,
        hands,
        human_hands,
        cup: s.cup.map(DVec3::from_array),
    })
}

/// The views look at the interaction, not at the sensor: `u` runs
/// horizontally from the robot's first base position towards the human's
/// first pelvis (the robot's heading if no human is seen), `w` to its left.
#[derive(Debug, Clone, Copy)]
struct Frame {
    origin: DVec3,
    u: DVec3,
    w: DVec3,
}

impl Frame {
    fn of(steps: &[Step]) -> Frame {
        let first = &steps[0];
        let origin = DVec3::new(first.robot.base[0], first.robot.base[1], 0.0);
        let heading = DVec3::new(first.robot.base[2].cos(), first.robot.base[2].sin(), 0.0);
        let towards = steps
            .iter()
            .find_map(|s| s.human.get(Joint::SpineBase.name()))
            .map(|p| DVec3::new(p[0], p[1], 0.0) - origin)
            .filter(|d| d.length() > 1e-6)
            .map_or(heading, |d| d.normalize());
        Frame {
            origin,
            u: towards,
            w: DVec3::Z.cross(towards),
        }
    }
    /// A point in a view, before scaling: side view `u` right and up up;
    /// top view `u` right and `w` up.
    fn project(&self, view: View, p: DVec3) -> (f64, f64) {
        let d = p - self.origin;
        match view {
            View::Side => (d.dot(self.u), -d.z),
            View::Top => (d.dot(self.u), -d.dot(self.w)),
        }
    }
}

/// Fits every point of the run into a view of `w x h` pixels with a margin.
#[derive(Debug, Clone, Copy)]
struct Fit {
    /// The view's left edge, pixels.
    left: f64,
    min: (f64, f64),
    scale: f64,
    ox: f64,
    oy: f64,
}

impl Fit {
    fn new(points: &[(f64, f64)], w: f64, h: f64, ox: f64, oy: f64) -> Fit {
        let mut lo = (f64::INFINITY, f64::INFINITY);
        let mut hi = (f64::NEG_INFINITY, f64::NEG_INFINITY);
        for &(u, v) in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            lo = (lo.0.min(u), lo.1.min(v));
            hi = (hi.0.max(u), hi.1.max(v));
        }
        if !lo.0.is_finite() || !lo.1.is_finite() {
            lo = (-1.0, -1.0);
            hi = (1.0, 1.0);
        }
        // A margin for the capsules' radii (Baxter's pedestal is the widest).
        let m = 0.45;
        lo = (lo.0 - m, lo.1 - m);
        hi = (hi.0 + m, hi.1 + m);
        let scale = (w / (hi.0 - lo.0)).min(h / (hi.1 - lo.1));
        // Centred in the view.
        Fit {
            min: lo,
            scale,
            left: ox,
            ox: ox + 0.5 * (w - (hi.0 - lo.0) * scale),
            oy: oy + 0.5 * (h - (hi.1 - lo.1) * scale),
        }
    }
    fn to(&self, uv: (f64, f64)) -> (f64, f64) {
        (
            self.ox + (uv.0 - self.min.0) * self.scale,
            self.oy + (uv.1 - self.min.1) * self.scale,
        )
    }
}

fn scenes(b: &Baxter, steps: &[Step]) -> Result<Vec<Scene>, SimError> {
    if steps.is_empty() {
        return Err(SimError::Render("the run has no steps".into()));
    }
    steps.iter().map(|s| scene(b, s)).collect()
}

/// Which view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum View {
    Side,
    Top,
}

/// A view: which, its frame, and its fit into pixels.
#[derive(Debug, Clone, Copy)]
struct Viewport {
    view: View,
    frame: Frame,
    fit: Fit,
}

impl Viewport {
    fn to(&self, p: DVec3) -> (f64, f64) {
        self.fit.to(self.frame.project(self.view, p))
    }
}

fn viewports(steps: &[Step], scenes: &[Scene], w: f64, h: f64, top_y: f64) -> [Viewport; 2] {
    let frame = Frame::of(steps);
    [View::Side, View::Top].map(|view| {
        let pr = |p: DVec3| frame.project(view, p);
        let mut pts = Vec::new();
        for s in scenes {
            for (a, b, _) in &s.robot {
                pts.push(pr(*a));
                pts.push(pr(*b));
            }
            for (a, b) in &s.bones {
                pts.push(pr(*a));
                pts.push(pr(*b));
            }
        }
        let ox = if view == View::Side { 0.0 } else { w };
        Viewport {
            view,
            frame,
            fit: Fit::new(&pts, w, h, ox, top_y),
        }
    })
}

/// The still: side view (from the robot towards the human, z up) and top
/// view: the robot at the start, the middle and the end (darker later),
/// the human at the same moments, the robot's and the human's hand paths
/// and the cup's.
pub fn still(b: &Baxter, steps: &[Step]) -> Result<String, SimError> {
    let scenes = scenes(b, steps)?;
    let (w, h) = (480.0, 420.0);
    let views = viewports(steps, &scenes, w, h, 30.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" font-family="Helvetica" font-size="13">"#,
        2.0 * w,
        h + 40.0,
        2.0 * w,
        h + 40.0
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let n = scenes.len();
    let moments = [0, n / 2, n - 1];
    for vp in &views {
        let fit = &vp.fit;
        let title = match vp.view {
            View::Side => "side view (robot to human, z up)",
            View::Top => "top view (robot to human, left up)",
        };
        let _ = writeln!(s, r#"<text x="{}" y="20">{title}</text>"#, fit.left + 12.0);
        let path = |pts: &mut dyn Iterator<Item = DVec3>, colour: &str, s: &mut String| {
            let d: Vec<String> = pts
                .map(|p| {
                    let (x, y) = vp.to(p);
                    format!("{x:.1},{y:.1}")
                })
                .collect();
            if d.len() > 1 {
                let _ = writeln!(
                    s,
                    r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.5"/>"#,
                    d.join(" ")
                );
            }
        };
        for (i, m) in moments.iter().enumerate() {
            let sc = &scenes[*m];
            let opacity = 0.25 + 0.3 * i as f64;
            for (a, c, r) in &sc.robot {
                let (p, q) = (vp.to(*a), vp.to(*c));
                let _ = writeln!(
                    s,
                    r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#c0392b" stroke-opacity="{opacity:.2}" stroke-width="{:.1}" stroke-linecap="round"/>"##,
                    p.0,
                    p.1,
                    q.0,
                    q.1,
                    2.0 * r * fit.scale
                );
            }
            for (a, c) in &sc.bones {
                let (p, q) = (vp.to(*a), vp.to(*c));
                let _ = writeln!(
                    s,
                    r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#2c3e50" stroke-opacity="{opacity:.2}" stroke-width="3" stroke-linecap="round"/>"##,
                    p.0, p.1, q.0, q.1
                );
            }
        }
        for hand in 0..2 {
            path(&mut scenes.iter().map(|x| x.hands[hand]), "#e67e22", &mut s);
            path(
                &mut scenes
                    .iter()
                    .filter_map(|x| x.human_hands.get(hand).copied()),
                "#2980b9",
                &mut s,
            );
        }
        path(&mut scenes.iter().filter_map(|x| x.cup), "#27ae60", &mut s);
        if let Some(c) = scenes.last().and_then(|x| x.cup) {
            let (x, y) = vp.to(c);
            let _ = writeln!(
                s,
                r##"<circle cx="{x:.1}" cy="{y:.1}" r="{:.1}" fill="#27ae60"/>"##,
                0.04 * fit.scale
            );
        }
    }
    let _ = writeln!(
        s,
        r##"<text x="12" y="{}">robot capsules red (start, middle, end: darker later), human dark blue, robot hand paths orange, human hand paths blue, cup green; t = {:.2} to {:.2} s</text>"##,
        h + 30.0,
        steps[0].t,
        steps[n - 1].t
    );
    let _ = writeln!(s, "</svg>");
    Ok(s)
}

/// Writes the animation of the whole run to `path`: both views, one frame
/// per `frame_every` steps, `fps` frames per second.
pub fn animation(
    b: &Baxter,
    steps: &[Step],
    frame_every: usize,
    fps: f64,
    path: &Path,
) -> Result<(), SimError> {
    use tiny_skia::{LineCap, Paint, PathBuilder, Pixmap, Stroke, Transform};
    let scenes = scenes(b, steps)?;
    let (w, h) = (240.0, 220.0);
    let views = viewports(steps, &scenes, w, h, 0.0);
    let (pw, ph) = ((2.0 * w) as u32, h as u32);
    let file = std::fs::File::create(path).map_err(|e| SimError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    let palette: Vec<u8> = (0..216u16)
        .flat_map(|i| [i / 36, (i / 6) % 6, i % 6].map(|c| (c * 51) as u8))
        .collect();
    let mut enc = gif::Encoder::new(
        std::io::BufWriter::new(file),
        pw as u16,
        ph as u16,
        &palette,
    )
    .map_err(|e| SimError::Render(e.to_string()))?;
    enc.set_repeat(gif::Repeat::Infinite)
        .map_err(|e| SimError::Render(e.to_string()))?;
    let delay = (100.0 / fps.max(1.0)).round() as u16;
    let line = |pm: &mut Pixmap, a: (f64, f64), c: (f64, f64), width: f64, rgb: [u8; 3]| {
        let mut pb = PathBuilder::new();
        pb.move_to(a.0 as f32, a.1 as f32);
        pb.line_to(c.0 as f32, c.1 as f32);
        if let Some(p) = pb.finish() {
            let mut paint = Paint::default();
            paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
            paint.anti_alias = true;
            let stroke = Stroke {
                width: width.max(1.0) as f32,
                line_cap: LineCap::Round,
                ..Stroke::default()
            };
            pm.stroke_path(&p, &paint, &stroke, Transform::identity(), None);
        }
    };
    for sc in scenes.iter().step_by(frame_every.max(1)) {
        let mut pm = Pixmap::new(pw, ph).ok_or_else(|| SimError::Render("pixmap".into()))?;
        pm.fill(tiny_skia::Color::WHITE);
        for vp in &views {
            let fit = &vp.fit;
            line(
                &mut pm,
                (fit.left, 0.0),
                (fit.left, h),
                1.0,
                [200, 200, 200],
            );
            for (a, c, r) in &sc.robot {
                line(
                    &mut pm,
                    vp.to(*a),
                    vp.to(*c),
                    2.0 * r * fit.scale,
                    [236, 140, 128],
                );
            }
            for (a, c) in &sc.bones {
                line(&mut pm, vp.to(*a), vp.to(*c), 3.0, [44, 62, 80]);
            }
            if let Some(cup) = sc.cup {
                let p = vp.to(cup);
                line(&mut pm, p, p, 0.08 * fit.scale, [39, 174, 96]);
            }
        }
        // One fixed palette for every frame (a 6 x 6 x 6 colour cube):
        // the drawing has a handful of colours and their anti-aliased
        // edges, so per-frame quantisation would buy nothing and cost three
        // quarters of a replay.
        let indices: Vec<u8> = pm
            .data()
            .chunks_exact(4)
            .map(|p| {
                let q = |c: u8| (u16::from(c) * 5 + 127) / 255;
                (36 * q(p[0]) + 6 * q(p[1]) + q(p[2])) as u8
            })
            .collect();
        let mut frame = gif::Frame {
            width: pw as u16,
            height: ph as u16,
            buffer: std::borrow::Cow::Owned(indices),
            ..gif::Frame::default()
        };
        frame.delay = delay;
        enc.write_frame(&frame)
            .map_err(|e| SimError::Render(e.to_string()))?;
    }
    Ok(())
}
