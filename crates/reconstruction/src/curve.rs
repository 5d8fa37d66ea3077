//! The adversarial learners' training curve: one CSV row per iteration, the
//! series plotted from it, and a curve restored from a checkpoint's CSV.

use swarm_learn::magail::IterationStats;
use swarm_sim::stats::mean;

use super::trained::CurvePlot;

const CURVE_HEADER: &str = "episodes,wall_s,true_return,disc_reward,disc_accuracy,policy_loss,value_loss,entropy,distance_greedy,distance_sampled\n";

/// The plotted series of a curve: true return, discriminator reward,
/// discriminator accuracy, behaviour distance.
type CurveSeries = [Vec<(f64, f64)>; 4];

/// The series, every row's true return, and the last wall time of a curve's CSV.
fn parse_curve(csv: &str) -> (CurveSeries, Vec<f64>, f64) {
    let mut series: CurveSeries = Default::default();
    let (mut last, mut wall) = (Vec::new(), 0.0);
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let num = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok());
        let Some(ep) = num(0) else { continue };
        wall = num(1).unwrap_or(wall);
        if let Some(t) = num(2) {
            series[0].push((ep, t));
            last.push(t);
        }
        if let Some(d) = num(3) {
            series[1].push((ep, d));
        }
        if let Some(a) = num(4) {
            series[2].push((ep, a));
        }
        if let (Some(g), Some(d)) = (num(8), num(9)) {
            series[3].push((ep, g.min(d)));
        }
    }
    (series, last, wall)
}

/// A training curve as it grows: its CSV text and its plotted series.
pub(super) struct Curve {
    /// The CSV text, header included.
    pub(super) csv: String,
    series: CurveSeries,
    /// Every row's true return.
    returns: Vec<f64>,
    /// Wall seconds trained before this run of the command (the restored curve's last).
    pub(super) wall_before: f64,
}

impl Curve {
    /// A new curve, or the one restored from a checkpoint's CSV.
    pub(super) fn new(resumed: Option<String>) -> Self {
        let csv = resumed.unwrap_or_else(|| CURVE_HEADER.to_string());
        let (series, returns, wall_before) = parse_curve(&csv);
        Self {
            csv,
            series,
            returns,
            wall_before,
        }
    }

    /// Appends the row of iteration `s`, `wall` seconds into training.
    pub(super) fn push(&mut self, s: &IterationStats, wall: f64) {
        let [truth, disc, acc, dist] = &mut self.series;
        let (dg, ds) = s
            .selection
            .map_or((String::new(), String::new()), |(g, d)| {
                dist.push((s.episodes as f64, g.min(d)));
                (format!("{g:.5}"), format!("{d:.5}"))
            });
        let accuracy = if s.disc_accuracy.is_finite() {
            acc.push((s.episodes as f64, s.disc_accuracy));
            format!("{:.4}", s.disc_accuracy)
        } else {
            String::new()
        };
        self.csv.push_str(&format!(
            "{},{wall:.3},{:.5},{:.5},{accuracy},{:.6},{:.6},{:.6},{dg},{ds}\n",
            s.episodes,
            s.true_return,
            s.disc_reward,
            s.update.policy_loss,
            s.update.value_loss,
            s.update.entropy
        ));
        truth.push((s.episodes as f64, s.true_return));
        disc.push((s.episodes as f64, s.disc_reward));
        self.returns.push(s.true_return);
    }

    /// Rows so far (iterations, those of a restored curve included).
    pub(super) fn rows(&self) -> u64 {
        self.returns.len() as u64
    }

    /// The mean true return of the last 10 rows (0 for none).
    pub(super) fn final_true_return(&self) -> f64 {
        let tail: Vec<f64> = self.returns.iter().rev().take(10).copied().collect();
        mean(&tail)
    }

    /// The CSV text and the plot.
    pub(super) fn into_parts(self) -> (String, CurvePlot) {
        let [truth, disc, acc, dist] = self.series;
        let plot = CurvePlot {
            x: "learner episodes",
            y: "return per episode / reward per agent-step",
            series: vec![
                ("true return (never trained on)", truth),
                ("discriminator reward per agent-step", disc),
                ("discriminator accuracy", acc),
                ("behaviour distance to the demonstrations", dist),
            ],
        };
        (self.csv, plot)
    }
}
