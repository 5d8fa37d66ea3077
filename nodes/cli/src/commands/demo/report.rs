//! What `demo` reports: a row per scenario, the whole run, and the table it
//! prints.

use std::path::Path;

use serde::Serialize;
use swarm_models::Yardstick;

/// One scenario's row of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct DemoRow {
    /// Scenario.
    pub scenario: String,
    /// Messages the observer recorded.
    pub recorded_messages: u64,
    /// Demonstrations reconstruct trained on.
    pub demonstrations: usize,
    /// What 1 is on replay's scale: `expert` where the shipped expert fits the
    /// scenario, else `observed`.
    pub normalization: Yardstick,
    /// The observed swarm's normalised true return (random 0, `normalization`
    /// 1) on the replayed episodes.
    pub observed_normalized: Option<f64>,
    /// The twin's.
    pub twin_normalized: Option<f64>,
    /// twin / observed.
    pub return_ratio: Option<f64>,
    /// The observed swarm's return against the expert (random 0, expert 1);
    /// none where no shipped expert fits.
    pub observed_normalized_expert: Option<f64>,
    /// The twin's return against the expert; none where no shipped expert fits.
    pub twin_normalized_expert: Option<f64>,
    /// The twin's return against the observed swarm (random 0, observed 1).
    pub twin_normalized_observed: Option<f64>,
    /// Feature distance, twin to observed swarm.
    pub feature_distance_twin: Option<f64>,
    /// Feature distance, random swarm to observed swarm.
    pub feature_distance_random: Option<f64>,
    /// Coverage overlap, twin and observed swarm.
    pub coverage_overlap_twin: f64,
    /// The twin's behaviour score against the replayed episodes (random swarm
    /// 0, 1 at the observed swarm's own spread).
    pub behaviour_twin: Option<f64>,
    /// For a swarm that does not hover (`timing = "sampled"`): the feature
    /// distances to its recorded poses in metres, twin and random swarm; the
    /// verdict uses these instead of the distances on cells.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub feature_distance_m: Option<[Option<f64>; 2]>,
    /// Whether the twin's return is at least 0.8 of the observed swarm's and its
    /// feature distance (in metres for a swarm that does not hover) at most
    /// half the random swarm's.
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
        "{:<20} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11} {:>11} {:>9}  report",
        "scenario",
        "obs/exp",
        "twin/exp",
        "twin/obs",
        "behaviour",
        "overlap",
        "dist twin",
        "dist random",
        "verdict",
    );
    for r in &report.rows {
        let (dist_twin, dist_random) = match r.feature_distance_m {
            Some([t, q]) => (format!("{} m", f(t)), format!("{} m", f(q))),
            None => (f(r.feature_distance_twin), f(r.feature_distance_random)),
        };
        println!(
            "{:<20} {:>9} {:>9} {:>9} {:>9} {:>9.3} {:>11} {:>11} {:>9}  {}",
            r.scenario,
            f(r.observed_normalized_expert),
            f(r.twin_normalized_expert),
            f(r.return_ratio),
            f(r.behaviour_twin),
            r.coverage_overlap_twin,
            dist_twin,
            dist_random,
            if r.twin_passes { "twin ok" } else { "short" },
            Path::new(&r.dir).join("report").display()
        );
    }
    println!(
        "\nobs/exp, twin/exp: normalised true return on the replayed episodes' starts (random 0, shipped expert 1; n/a where no shipped expert fits the scenario); twin/obs: the twin's against the observed swarm (random 0, observed 1); behaviour: the twin's behaviour score against the replayed episodes (random 0, 1 at their own spread); overlap: how much of the cells the twin visited the observed swarm visited too (1: the same visits; replay's summary.md gives the random swarm's beside it); dist: feature-distribution distance to the observed swarm (0 is indistinguishable; in metres, to its poses, for a swarm that does not hover). 'twin ok' means twin/obs >= 0.8 and dist twin <= half of dist random. {:.0} s in all, DDS domain {}.",
        report.wall_time_s, report.domain_id
    );
}
