//! The experiments' figures: box plots of returns, bars of normalised returns,
//! coverage heat maps and motion-layer traces (PNG, the embedded font).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use swarm_sim::{EntityKind, Scenario, Summary};

use crate::plot::{DrawResult, draw_png, register_font};

/// Quartiles of the finite values of `v`: min, q1, median, q3, max (NaNs
/// for none), as [`Summary`] computes them.
pub fn five_numbers(v: &[f64]) -> [f64; 5] {
    let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    Summary::of(&finite).map_or([f64::NAN; 5], |s| [s.min, s.q1, s.median, s.q3, s.max])
}

/// One panel of box plots: a title and `(label, values)` boxes.
pub struct BoxPanel {
    /// Panel title.
    pub title: String,
    /// Boxes, left to right.
    pub boxes: Vec<(String, Vec<f64>)>,
}

/// Box plots (whiskers at min and max), one panel per scenario side by side.
pub fn box_plots(
    path: &Path,
    title: &str,
    y_label: &str,
    panels: &[BoxPanel],
) -> anyhow::Result<()> {
    register_font();
    let width = (420 * panels.len().max(1) as u32).max(900);
    draw_png(path, (width, 520), |root| {
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 18))?;
        let areas = root.split_evenly((1, panels.len().max(1)));
        for (panel, area) in panels.iter().zip(areas) {
            let stats: Vec<[f64; 5]> = panel.boxes.iter().map(|(_, v)| five_numbers(v)).collect();
            let (lo, hi) = bounds(stats.iter().flat_map(|s| s.iter().copied()));
            let n = panel.boxes.len();
            let labels: Vec<String> = panel.boxes.iter().map(|(l, _)| l.clone()).collect();
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(70)
                .y_label_area_size(60)
                .build_cartesian_2d(-0.5f64..(n as f64 - 0.5), lo..hi)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(n)
                .x_label_formatter(&|x| {
                    let k = x.round();
                    if (x - k).abs() < 0.01 && k >= 0.0 && (k as usize) < labels.len() {
                        labels[k as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .x_label_style(("sans-serif", 13))
                .y_desc(y_label)
                .draw()?;
            for (k, s) in stats.iter().enumerate() {
                if !s[0].is_finite() {
                    continue;
                }
                let x = k as f64;
                let color = Palette99::pick(k).to_rgba();
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.3, s[1]), (x + 0.3, s[3])],
                    color.mix(0.35).filled(),
                )))?;
                chart.draw_series(std::iter::once(Rectangle::new(
                    [(x - 0.3, s[1]), (x + 0.3, s[3])],
                    color.stroke_width(2),
                )))?;
                for seg in [
                    vec![(x - 0.3, s[2]), (x + 0.3, s[2])],
                    vec![(x, s[0]), (x, s[1])],
                    vec![(x, s[3]), (x, s[4])],
                    vec![(x - 0.12, s[0]), (x + 0.12, s[0])],
                    vec![(x - 0.12, s[4]), (x + 0.12, s[4])],
                ] {
                    chart.draw_series(std::iter::once(PathElement::new(
                        seg,
                        BLACK.stroke_width(2),
                    )))?;
                }
            }
        }
        Ok(())
    })
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-3);
    (lo - pad, hi + pad)
}

/// One group of bars: a name and `(label, value)` bars.
pub struct BarGroup {
    /// Group name (a scenario).
    pub name: String,
    /// Bars, left to right.
    pub bars: Vec<(String, f64)>,
}

/// Grouped bars with a legend of the bar labels (taken from the first group),
/// and a dashed line at 1 and at 0.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    groups: &[BarGroup],
) -> anyhow::Result<()> {
    register_font();
    draw_png(path, (1350, 520), |root| {
        root.fill(&WHITE)?;
        let (root, legend) = root.split_horizontally(1080);
        let per = groups.first().map_or(1, |g| g.bars.len()).max(1);
        let (lo, hi) = bounds(
            groups
                .iter()
                .flat_map(|g| g.bars.iter().map(|b| b.1))
                .chain([0.0, 1.0]),
        );
        let names: Vec<String> = groups.iter().map(|g| g.name.clone()).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(-0.5f64..(groups.len() as f64 - 0.5), lo.min(0.0)..hi)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(groups.len())
            .x_label_formatter(&|x| {
                let k = x.round();
                if (x - k).abs() < 0.01 && k >= 0.0 && (k as usize) < names.len() {
                    names[k as usize].clone()
                } else {
                    String::new()
                }
            })
            .y_desc(y_label)
            .draw()?;
        let w = 0.8 / per as f64;
        for b in 0..per {
            let color = Palette99::pick(b).to_rgba();
            let label = groups
                .first()
                .and_then(|g| g.bars.get(b))
                .map_or(String::new(), |x| x.0.clone());
            chart.draw_series(groups.iter().enumerate().filter_map(|(g, group)| {
                let v = group.bars.get(b)?.1;
                v.is_finite().then(|| {
                    let x0 = g as f64 - 0.4 + b as f64 * w;
                    Rectangle::new([(x0, 0.0), (x0 + w * 0.9, v)], color.filled())
                })
            }))?;
            // The legend sits beside the chart, never over a bar.
            let y = 60 + 26 * b as i32;
            legend.draw(&Rectangle::new([(10, y - 7), (26, y + 7)], color.filled()))?;
            legend.draw(&Text::new(
                label,
                (34, y - 8),
                ("sans-serif", 15).into_font().color(&BLACK),
            ))?;
        }
        for level in [0.0, 1.0] {
            chart.draw_series(DashedLineSeries::new(
                vec![(-0.5, level), (groups.len() as f64 - 0.5, level)],
                6,
                4,
                BLACK.mix(0.6).stroke_width(1),
            ))?;
        }
        Ok(())
    })
}

/// A grid of visit counts, `counts[y * width + x]`, with marked cells.
pub struct HeatMap {
    /// Panel title.
    pub title: String,
    /// Cells along x.
    pub width: u16,
    /// Cells along y.
    pub height: u16,
    /// Visits per cell.
    pub counts: Vec<u32>,
    /// `(x, y, mark)`: the fixed entities.
    pub marks: Vec<(u16, u16, &'static str)>,
}

/// Heat maps stacked vertically (the paper's Figure 4: expert above learner).
pub fn heat_maps(path: &Path, title: &str, maps: &[HeatMap]) -> anyhow::Result<()> {
    register_font();
    draw_png(path, (460, 40 + 420 * maps.len().max(1) as u32), |root| {
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 20))?;
        for (map, area) in maps.iter().zip(root.split_evenly((maps.len().max(1), 1))) {
            heat_map(&area, map)?;
        }
        Ok(())
    })
}

fn heat_map(area: &DrawingArea<BitMapBackend, Shift>, map: &HeatMap) -> DrawResult<()> {
    let (w, h) = (f64::from(map.width), f64::from(map.height));
    let mut chart = ChartBuilder::on(area)
        .caption(&map.title, ("sans-serif", 16))
        .margin(8)
        .margin_right(20)
        .x_label_area_size(36)
        .y_label_area_size(44)
        .build_cartesian_2d(0f64..w, 0f64..h)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (cell)")
        .y_desc("y (cell)")
        .draw()?;
    let max = map.counts.iter().copied().max().unwrap_or(0).max(1);
    chart.draw_series(
        (0..map.height)
            .flat_map(|y| (0..map.width).map(move |x| (x, y)))
            .map(|(x, y)| {
                let c = map
                    .counts
                    .get(usize::from(y) * usize::from(map.width) + usize::from(x))
                    .copied()
                    .unwrap_or(0);
                let t = f64::from(c) / f64::from(max);
                let color = heat_color(t);
                Rectangle::new(
                    [
                        (f64::from(x), f64::from(y)),
                        (f64::from(x) + 1.0, f64::from(y) + 1.0),
                    ],
                    color.filled(),
                )
            }),
    )?;
    chart.draw_series(map.marks.iter().map(|&(x, y, mark)| {
        Text::new(
            mark.to_string(),
            (f64::from(x) + 0.5, f64::from(y) + 0.5),
            centred(20),
        )
    }))?;
    Ok(())
}

/// Black text centred on its anchor.
fn centred(size: u32) -> TextStyle<'static> {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    ("sans-serif", size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center))
}

/// White (never visited) through yellow to dark red (most visited).
fn heat_color(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64, u: f64| (a + (b - a) * u).round() as u8;
    if t < 0.5 {
        let u = t / 0.5;
        RGBColor(255, lerp(255.0, 200.0, u), lerp(255.0, 40.0, u))
    } else {
        let u = (t - 0.5) / 0.5;
        RGBColor(
            lerp(255.0, 150.0, u),
            lerp(200.0, 0.0, u),
            lerp(40.0, 20.0, u),
        )
    }
}

/// One panel of motion-layer traces: `tracks[drone]` as (x, y) metres.
pub struct TracePanel {
    /// Panel title.
    pub title: String,
    /// One path per drone.
    pub tracks: Vec<Vec<(f64, f64)>>,
    /// `(x, y, mark)` in metres: the fixed entities.
    pub marks: Vec<(f64, f64, &'static str)>,
}

/// Position traces side by side over the arena `[min x, max x, min y, max y]`,
/// metres (the paper's Figure 1).
pub fn traces(
    path: &Path,
    title: &str,
    arena: [f64; 4],
    panels: &[TracePanel],
) -> anyhow::Result<()> {
    register_font();
    draw_png(path, (420 * panels.len().max(1) as u32, 470), |root| {
        root.fill(&WHITE)?;
        let root = root.titled(title, ("sans-serif", 22))?;
        for (panel, area) in panels
            .iter()
            .zip(root.split_evenly((1, panels.len().max(1))))
        {
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(30)
                .y_label_area_size(36)
                .build_cartesian_2d(arena[0]..arena[1], arena[2]..arena[3])?;
            chart
                .configure_mesh()
                .x_desc("x (m)")
                .y_desc("y (m)")
                .draw()?;
            for (d, track) in panel.tracks.iter().enumerate() {
                let color = Palette99::pick(d).to_rgba();
                chart.draw_series(LineSeries::new(
                    track.iter().copied(),
                    color.stroke_width(1),
                ))?;
                if let Some(&start) = track.first() {
                    chart.draw_series(std::iter::once(Circle::new(start, 4, color.filled())))?;
                }
            }
            chart.draw_series(
                panel
                    .marks
                    .iter()
                    .map(|&(x, y, mark)| Text::new(mark.to_string(), (x, y), centred(20))),
            )?;
        }
        Ok(())
    })
}

/// The fixed entities of `scenario` as figure marks: `(x, y, letter)` with X an
/// active UAV, O an inactive one, H a home.
pub fn marks(scenario: &Scenario) -> Vec<(u16, u16, &'static str)> {
    let mark = match scenario.entities.kind {
        EntityKind::ActiveUav => "X",
        EntityKind::InactiveUav => "O",
        EntityKind::Home => "H",
    };
    scenario
        .entities
        .cells
        .iter()
        .map(|c| (c[0], c[1], mark))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn five_numbers_by_hand() {
        assert_eq!(
            five_numbers(&[3.0, 1.0, 2.0, 5.0, 4.0]),
            [1.0, 2.0, 3.0, 4.0, 5.0]
        );
        let q = five_numbers(&[0.0, 10.0]);
        assert_eq!(q, [0.0, 2.5, 5.0, 7.5, 10.0]);
        assert!(five_numbers(&[]).iter().all(|x| x.is_nan()));
        assert_eq!(
            five_numbers(&[1.0, f64::NAN, 3.0, f64::INFINITY]),
            [1.0, 1.5, 2.0, 2.5, 3.0]
        );
        assert!(
            five_numbers(&[f64::NAN, f64::NEG_INFINITY])
                .iter()
                .all(|x| x.is_nan())
        );
    }
}
