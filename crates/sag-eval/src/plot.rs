//! The evaluation's pictures (plotters, SVG): a bar chart of the mean
//! joint-angle differences (Table II), and per interaction the difference
//! over the normalised time of the runs, one line per method.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::Score;
use crate::report::Results;

/// Bins of normalised run time of [`Score::difference_over_time`].
pub const PLOT_BINS: usize = 20;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// A chart of these coordinates on the SVG backend.
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One curve of [`over_time`]: the method's index and name, and its points.
type Curve<'a> = (usize, &'a String, Vec<(f64, f64)>);

/// The series' legend, upper right.
fn legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

/// `table.svg`: per interaction, one bar per method.
pub fn bar_chart(r: &Results, methods: &[String], path: &Path) -> Result<(), String> {
    let cats: Vec<&String> = r.categories.keys().collect();
    let value = |c: &String, m: &String| {
        r.categories
            .get(c)
            .and_then(|x| x.methods.get(m))
            .and_then(|x| x.mean_joint_angle_difference)
    };
    let top = cats
        .iter()
        .flat_map(|c| methods.iter().filter_map(move |m| value(c, m)))
        .fold(0.1f64, f64::max)
        * 1.15;
    let root = SVGBackend::new(path, (960, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Mean joint-angle difference to agent 2, radians (lower is better)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..cats.len().max(1) as f64, 0f64..top)
        .map_err(err)?;
    let names: Vec<String> = cats.iter().map(|c| (*c).clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(2 * names.len() + 1)
        .x_label_formatter(&|x: &f64| {
            let k = x.floor();
            if (x - k - 0.5).abs() < 0.26 {
                names.get(k as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc("rad")
        .draw()
        .map_err(err)?;
    let n = methods.len().max(1) as f64;
    for (mi, m) in methods.iter().enumerate() {
        let color = Palette99::pick(mi).to_rgba();
        let bars: Vec<Rectangle<(f64, f64)>> = cats
            .iter()
            .enumerate()
            .filter_map(|(ci, c)| {
                value(c, m).map(|y| {
                    let x0 = ci as f64 + 0.1 + mi as f64 * 0.8 / n;
                    Rectangle::new([(x0, 0.0), (x0 + 0.72 / n, y)], color.filled())
                })
            })
            .collect();
        chart
            .draw_series(bars)
            .map_err(err)?
            .label(m.as_str())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], color.filled()));
    }
    legend(&mut chart)?;
    root.present().map_err(err)
}

/// `difference-CATEGORY.svg`: the mean over the test recordings of each
/// method's joint-angle difference in each bin of normalised run time.
pub fn over_time(
    scores: &[Score],
    category: &str,
    methods: &[String],
    path: &Path,
) -> Result<(), String> {
    let curve = |m: &String| -> Vec<(f64, f64)> {
        (0..PLOT_BINS)
            .filter_map(|b| {
                let v: Vec<f64> = scores
                    .iter()
                    .filter(|s| s.category == category && &s.method == m)
                    .filter_map(|s| s.difference_over_time.get(b).copied().flatten())
                    .collect();
                (!v.is_empty()).then(|| {
                    (
                        (b as f64 + 0.5) / PLOT_BINS as f64,
                        v.iter().sum::<f64>() / v.len() as f64,
                    )
                })
            })
            .collect()
    };
    let curves: Vec<Curve<'_>> = methods
        .iter()
        .enumerate()
        .map(|(i, m)| (i, m, curve(m)))
        .collect();
    let top = curves
        .iter()
        .flat_map(|c| c.2.iter().map(|p| p.1))
        .fold(0.1f64, f64::max)
        * 1.1;
    let root = SVGBackend::new(path, (800, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{category}: joint-angle difference to agent 2 over the run"),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..1f64, 0f64..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("normalised time")
        .y_desc("rad")
        .draw()
        .map_err(err)?;
    for (i, m, points) in curves {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))
            .map_err(err)?
            .label(m.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 14, y)], color.stroke_width(2))
            });
    }
    legend(&mut chart)?;
    root.present().map_err(err)
}

/// `recognition.svg`: the share of test recordings recognised right
/// against the fraction of each observed, with chance.
pub fn recognition(r: &crate::recognition::RecognitionResults, path: &Path) -> Result<(), String> {
    let root = SVGBackend::new(path, (640, 400)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "recognising the interaction ({} options, {} test recordings)",
                r.options.len(),
                r.files.len()
            ),
            ("sans-serif", 18),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0f64..1f64, 0f64..1f64)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("fraction of the interaction observed")
        .y_desc("accuracy")
        .draw()
        .map_err(err)?;
    let points: Vec<(f64, f64)> = r
        .fractions
        .iter()
        .copied()
        .zip(r.accuracy.iter().copied())
        .collect();
    let color = Palette99::pick(0).to_rgba();
    chart
        .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
        .map_err(err)?
        .label("sag (online)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], color.stroke_width(2)));
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
        .map_err(err)?;
    let grey = BLACK.mix(0.5);
    chart
        .draw_series(LineSeries::new(
            vec![(0.0, r.chance), (1.0, r.chance)],
            grey.stroke_width(1),
        ))
        .map_err(err)?
        .label("chance")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 14, y)], grey.stroke_width(1)));
    legend(&mut chart)?;
    root.present().map_err(err)
}
