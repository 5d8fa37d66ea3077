//! What `demo` reports: a row per scenario, the whole run, and the table it
//! prints.

use std::path::Path;

use serde::Serialize;

/// One scenario's row of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct DemoRow {
    /// Scenario.
    pub scenario: String,
    /// Messages the observer recorded.
    pub recorded_messages: u64,
    /// Demonstrations reconstruct trained on.
    pub demonstrations: usize,
    /// The observed swarm's normalised true return (random 0, expert 1) on the
    /// replayed episodes.
    pub observed_normalized: Option<f64>,
    /// The twin's.
    pub twin_normalized: Option<f64>,
    /// twin / observed.
    pub return_ratio: Option<f64>,
    /// Feature distance, twin to observed swarm.
    pub feature_distance_twin: Option<f64>,
    /// Feature distance, random swarm to observed swarm.
    pub feature_distance_random: Option<f64>,
    /// Coverage overlap, twin and observed swarm.
    pub coverage_overlap_twin: f64,
    /// Whether the twin's return is at least 0.8 of the observed swarm's and its
    /// feature distance at most half the random swarm's.
    pub twin_passes: bool,
    /// Wall seconds of each stage: record, reconstruct, replay.
    pub stage_seconds: [f64; 3],
    /// The scenario's folder (bag, model, report, logs).
    pub dir: String,
}

/// What `demo --json` prints.
#[derive(Debug, Clone, Serialize)]
pub struct DemoReport {
    /// The DDS domain the nodes used.
    pub domain_id: u16,
    /// Per scenario.
    pub rows: Vec<DemoRow>,
    /// Wall seconds.
    pub wall_time_s: f64,
}

/// Prints the summary table of `report`.
pub(super) fn print_table(report: &DemoReport) {
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    println!();
    println!(
        "{:<20} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11} {:>9}  report",
        "scenario",
        "observed",
        "twin",
        "twin/obs",
        "overlap",
        "dist twin",
        "dist random",
        "verdict",
    );
    for r in &report.rows {
        println!(
            "{:<20} {:>9} {:>9} {:>9} {:>9.3} {:>11} {:>11} {:>9}  {}",
            r.scenario,
            f(r.observed_normalized),
            f(r.twin_normalized),
            f(r.return_ratio),
            r.coverage_overlap_twin,
            f(r.feature_distance_twin),
            f(r.feature_distance_random),
            if r.twin_passes { "twin ok" } else { "short" },
            Path::new(&r.dir).join("report").display()
        );
    }
    println!(
        "\nobserved / twin: normalised true return (random 0, expert 1) on the replayed episodes; dist: feature-distribution distance to the observed swarm (0 is indistinguishable). 'twin ok' means twin/obs >= 0.8 and dist twin <= half of dist random. {:.0} s in all, DDS domain {}.",
        report.wall_time_s, report.domain_id
    );
}
