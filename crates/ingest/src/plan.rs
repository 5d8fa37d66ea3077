//! Choosing the timing to resample with: the scenario's as written (pinned),
//! or what the poses told, with the scenario's own numbers where they fit.

use swarm_sim::Scenario;

use super::report::Doubt;
use super::timing::{
    CONTINUOUS, InferredTiming, Lattice, MIN_HOVER_SHARE, RecordingTiming, Split, TimingEstimate,
    TimingOrigin,
};

/// An inferred period within this share of the scenario's fits it.
const PERIOD_FIT: f64 = 0.01;
/// An inferred phase within this many seconds of the scenario's take-off fits it.
const PHASE_FIT_S: f64 = 0.1;
/// A robot hovers at a sample when its poses around it lie within this radius
/// of each other, metres, when the noise of the poses is not known (pinned).
const HOVER_RADIUS_M: f64 = 0.01;
/// With this many moves or more, a swarm whose moves fit no grid of goals is
/// in doubt rather than a swarm that hovers.
pub const MOVES_TO_FIT: usize = 12;
/// Move events this far past an episode's last step (periods), and at least
/// this many, say that another run follows within it.
const LATE_PERIODS: f64 = 0.5;
const LATE_EVENTS: usize = 2;
/// A fit that leaves more than this share of the move events off its grid
/// is in doubt.
const MAX_OFF_GRID: f64 = 0.1;

/// How the second pass resamples.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Plan {
    /// The timing.
    pub timing: RecordingTiming,
    /// Without markers: the start of every episode after the first, ns; empty
    /// for episodes of fixed length.
    pub boundaries_ns: Vec<u64>,
    /// What ended the episode before each boundary.
    pub splits: Vec<Split>,
    /// Without markers: poses before this are before the first episode.
    pub first_start_ns: Option<u64>,
    /// Radius within which a robot's poses around a sample count as a hover, m.
    pub hover_radius_m: f64,
    /// What the user should know about the choice.
    pub warnings: Vec<String>,
    /// Where the choice is in doubt: what, and what to pin.
    pub doubts: Vec<Doubt>,
    /// The swarm's move events (ns, sorted) that the resampled cells must
    /// agree with; empty where the timing was not fitted to them.
    pub events_ns: Vec<u64>,
}

/// `takeoff` moved by whole periods into `[-period / 4, 3 period / 4)`, the
/// range an inferred phase lies in.
fn wrapped(takeoff: f64, period: f64) -> f64 {
    takeoff - ((takeoff + 0.25 * period) / period).floor() * period
}

/// Whether the scenario's period and take-off fit what the poses told: the
/// inferred period within 1 % of the scenario's and the phase within 0.1 s of
/// its take-off; or (a swarm whose every move came on every second or third
/// goal) the inferred period within 1 % of a whole multiple of the scenario's,
/// the phase on the scenario's grid, and the episodes exactly the scenario's
/// steps long on it.
fn scenario_fits(
    scenario: &Scenario,
    estimate: &TimingEstimate,
    inferred: &InferredTiming,
) -> bool {
    let m = &scenario.motion;
    let (period, takeoff) = (m.control_period_s, m.takeoff_s);
    let n = (inferred.control_period_s / period).round().max(1.0);
    let period_fits = (inferred.control_period_s - n * period).abs() <= PERIOD_FIT * n * period;
    if n == 1.0 {
        return period_fits && (inferred.phase_s - wrapped(takeoff, period)).abs() <= PHASE_FIT_S;
    }
    period_fits
        && wrapped(inferred.phase_s - takeoff, period).abs() <= PHASE_FIT_S
        && estimate.steps_for(period, takeoff) == Some(scenario.episode.steps)
}

impl Plan {
    /// The scenario's numbers as written, checked against what `estimate`
    /// told of the moves: the cells must agree with the move events, and
    /// episodes cut by fixed length without markers are warned of.
    pub(super) fn pinned_checked(scenario: &Scenario, estimate: &TimingEstimate) -> Self {
        let mut plan = Self::pinned(scenario);
        plan.events_ns = estimate.events_ns.clone();
        plan.doubts.extend(continuous(estimate));
        if !estimate.used_markers {
            plan.warnings.push(format!(
                "no /arena/episode markers, and the timing pinned: the poses were cut into episodes of {} steps of {:.3} s after {:.3} s, each from the first pose after the last; an episode whose cells disagree with the robots' moves is left out",
                plan.timing.steps, plan.timing.control_period_s, plan.timing.phase_s
            ));
        }
        plan
    }

    /// A swarm that does not hover, read at the scenario's period from its
    /// take-off after each episode's start (`timing = "sampled"`): episodes at
    /// markers, else where the poses fall silent or the robots jump, else of
    /// the scenario's length.
    pub(super) fn sampled(scenario: &Scenario, estimate: &TimingEstimate) -> Self {
        let mut plan = Self::pinned(scenario);
        plan.timing.origin = TimingOrigin::Sampled;
        if let Some(t) = estimate.inferred.as_ref().filter(|_| {
            estimate
                .hover_share()
                .is_some_and(|s| s >= 3.0 * super::timing::MIN_HOVER_SHARE)
        }) {
            plan.warnings.push(format!(
                "the robots hover between moves ({:.0}% of the time) on a grid of goals every {:.3} s after {:.3} s: `timing = \"sampled\"` reads the cells they pass at the scenario's period, not the ones they chose; for such a swarm `timing = \"auto\"` reads those",
                100.0 * estimate.hover_share().unwrap_or(0.0),
                t.control_period_s,
                t.phase_s
            ));
        }
        if !estimate.used_markers {
            plan.boundaries_ns = estimate.boundaries_ns.clone();
            plan.splits = estimate.splits.clone();
            if plan.boundaries_ns.is_empty() {
                plan.warnings.push(format!(
                    "no /arena/episode markers and no pause or reset between episodes: the poses were cut into episodes of {} steps of {:.3} s after {:.3} s; record with markers, or each run as its own bag, if the episodes differ",
                    plan.timing.steps, plan.timing.control_period_s, plan.timing.phase_s
                ));
            }
        }
        plan
    }

    /// The scenario's numbers as written.
    pub(super) fn pinned(scenario: &Scenario) -> Self {
        let m = &scenario.motion;
        Self {
            timing: RecordingTiming {
                control_period_s: m.control_period_s,
                phase_s: m.takeoff_s,
                steps: scenario.episode.steps,
                origin: TimingOrigin::Pinned,
                inferred: None,
                hover_share: None,
            },
            boundaries_ns: Vec::new(),
            splits: Vec::new(),
            first_start_ns: None,
            hover_radius_m: HOVER_RADIUS_M,
            warnings: Vec::new(),
            doubts: Vec::new(),
            events_ns: Vec::new(),
        }
    }

    /// What `estimate` told, with the scenario's numbers where they fit.
    pub(super) fn auto(scenario: &Scenario, estimate: &TimingEstimate) -> Self {
        let m = &scenario.motion;
        let (period, takeoff) = (m.control_period_s, m.takeoff_s);
        let mut plan = Self::pinned(scenario);
        plan.hover_radius_m = (2.0 * estimate.move_threshold_m).max(0.005);
        plan.timing.inferred = estimate.inferred.clone();
        match &estimate.inferred {
            None => {
                plan.timing.origin = TimingOrigin::ScenarioFallback;
                if estimate.moves >= MOVES_TO_FIT {
                    plan.doubts.push(Doubt {
                        what: format!(
                            "the robots moved {} times, but on no grid of goals that the timing fit could find: the scenario's control period ({period} s after a take-off of {takeoff} s, {} steps) was used unchecked",
                            estimate.moves, scenario.episode.steps
                        ),
                        pin: "runs one after another with no silence, flight or landing between them look so: record with /arena/episode markers, or each run as its own bag; if the swarm's numbers are the scenario's, pin them: `[episode] timing = \"pinned\"`".into(),
                    });
                } else {
                    plan.warnings.push(format!(
                        "too few moves between cells to infer the recording's control period: resampled with the scenario's (control_period_s = {period} s, takeoff_s = {takeoff} s, {} steps)",
                        scenario.episode.steps
                    ));
                }
            }
            Some(inferred) => {
                plan.events_ns = estimate.events_ns.clone();
                let fits = scenario_fits(scenario, estimate, inferred);
                let t = &mut plan.timing;
                if fits {
                    t.origin = TimingOrigin::ScenarioFits;
                    t.steps = estimate.steps_for(period, takeoff).unwrap_or(t.steps);
                } else {
                    t.origin = TimingOrigin::Inferred;
                    t.control_period_s = inferred.control_period_s;
                    t.phase_s = inferred.phase_s;
                    t.steps = inferred.steps.unwrap_or(t.steps);
                }
                if let Some(d) = off_the_grid(inferred) {
                    plan.doubts.push(d);
                }
                if !fits || t.steps != scenario.episode.steps {
                    plan.doubts.push(Doubt {
                        what: format!(
                            "scenario `{}` says {} steps of {period} s after a take-off of {takeoff} s; the poses say {} steps of {:.3} s after {:.3} s (from {} moves)",
                            scenario.name,
                            scenario.episode.steps,
                            t.steps,
                            inferred.control_period_s,
                            inferred.phase_s,
                            inferred.moves
                        ),
                        pin: "write a scenario for this swarm with `swarmtwin scenario from-bag`; or, if the scenario's numbers are right, resample with them: `[episode] timing = \"pinned\"`".into(),
                    });
                }
            }
        }
        plan.doubts.extend(continuous(estimate));
        // The lattice is inferred once (it sorts every hover) for both checks.
        if let Ok(lattice) = estimate.lattice() {
            if let Some(w) = cell_mismatch(scenario, &lattice) {
                plan.warnings.push(w);
            } else if let Some(w) = corner_mismatch(scenario, &lattice) {
                plan.warnings.push(w);
            }
        }
        if !estimate.used_markers {
            // Episodes cut by fixed length (no boundary found) are the
            // scenario's steps by construction.
            let t = &plan.timing;
            if let Some(d) = late_moves(estimate, t.control_period_s, t.phase_s, t.steps) {
                plan.doubts.push(d);
            }
            plan.boundaries_ns = estimate.boundaries_ns.clone();
            plan.splits = estimate.splits.clone();
            plan.first_start_ns = estimate.first_start_ns;
            if plan.boundaries_ns.is_empty() {
                plan.warnings.push(format!(
                    "no /arena/episode markers and no pause or reset between episodes: the poses were cut into episodes of {} steps of {:.3} s after {:.3} s; record with markers if the episodes differ",
                    plan.timing.steps, plan.timing.control_period_s, plan.timing.phase_s
                ));
            }
        }
        plan
    }
}

/// A swarm that hovered less than [`MIN_HOVER_SHARE`] of the time, read as
/// one that moves cell to cell: the cells at each sample are the ones the
/// robots happened to pass.
fn continuous(estimate: &TimingEstimate) -> Option<Doubt> {
    let share = estimate.hover_share().filter(|&s| s < MIN_HOVER_SHARE)?;
    let how = estimate.flow.map_or(String::new(), |f| {
        format!(", at a median {:.2} m/s", f.median_speed_mps)
    });
    Some(Doubt {
        what: format!(
            "the robots hovered {:.1}% of the time recorded{how}: {CONTINUOUS}; read as a swarm that hovers, its cells at each step are the ones the robots happened to pass",
            100.0 * share
        ),
        pin: "read it onto cells at a period of your choosing: `swarmtwin scenario from-bag BAG --discretise` writes a scenario with `[episode] timing = \"sampled\"` (the nearest cell of a chosen size every control period)".into(),
    })
}

/// A fit that left many of the swarm's move events off its grid of goals:
/// a period that is not the swarm's, or runs whose goals lie on different
/// grids within one episode.
pub(super) fn off_the_grid(inferred: &InferredTiming) -> Option<Doubt> {
    let off = inferred.events.saturating_sub(inferred.explained);
    ((off as f64) > MAX_OFF_GRID * inferred.events as f64).then(|| Doubt {
        what: format!(
            "{off} of the swarm's {} move events lie off the fitted grid of goals (every {:.3} s after {:.3} s): the period is not the swarm's, or an episode holds runs with no boundary found between them",
            inferred.events, inferred.control_period_s, inferred.phase_s
        ),
        pin: "record with /arena/episode markers, or each run as its own bag (`--bag runs/`); if the swarm's period is known, pin it: `[episode] timing = \"pinned\"` with `[motion] control_period_s` and `takeoff_s`".into(),
    })
}

/// Episodes found without markers (split at a pause, a reset, a flight or a
/// landing: not cut by fixed length) in which the swarm went on moving after
/// their last step had ended: two runs with no boundary found between them.
pub(super) fn late_moves(
    estimate: &TimingEstimate,
    period_s: f64,
    phase_s: f64,
    steps: u32,
) -> Option<Doubt> {
    if estimate.used_markers || estimate.boundaries_ns.is_empty() {
        return None;
    }
    let end = phase_s + (f64::from(steps) + LATE_PERIODS) * period_s;
    let late: Vec<(usize, usize, f64)> = estimate
        .episode_events_s
        .iter()
        .enumerate()
        .filter_map(|(k, events)| {
            let after: Vec<f64> = events.iter().copied().filter(|&t| t > end).collect();
            (after.len() >= LATE_EVENTS).then(|| (k, after.len(), after[0]))
        })
        .collect();
    let &(first, moves, at) = late.first()?;
    Some(Doubt {
        what: format!(
            "without /arena/episode markers, {} episodes went on moving after their {} steps had ended (first: episode {first}, {moves} moves from {at:.1} s after its start): each may hold two runs with no pause, flight or landing found between them",
            late.len(),
            steps
        ),
        pin: "record with /arena/episode markers, or each run as its own bag (`--bag runs/`); or, if the episodes are longer, `[episode] steps`".into(),
    })
}

/// A warning when the robots hover on cells of another size than the
/// scenario's (`arena / grid` along each axis, by more than a tenth): a grid
/// changed without its arena, or another swarm's scenario.
fn cell_mismatch(scenario: &Scenario, lattice: &Lattice) -> Option<String> {
    let m = &scenario.motion;
    let ours = (
        m.arena_x_m / f64::from(scenario.grid.width),
        m.arena_y_m / f64::from(scenario.grid.height),
    );
    let off = |seen: f64, want: f64| (seen - want).abs() > 0.1 * want;
    (off(lattice.cell_x_m, ours.0) || off(lattice.cell_y_m, ours.1)).then(|| {
        format!(
            "the robots hover on cells of {:.3} m x {:.3} m, the scenario's are {:.3} m x {:.3} m ([motion] arena_x_m / [grid] width, arena_y_m / height): change the arena with the grid, or write a scenario for this swarm with `swarmtwin scenario from-bag`",
            lattice.cell_x_m, lattice.cell_y_m, ours.0, ours.1
        )
    })
}

/// A warning when the robots hover on cells whose corners lie elsewhere than
/// the scenario's (`[motion] arena_origin_m` plus whole cells, by more than a
/// fifth of a cell along an axis): an arena laid out in another frame.
fn corner_mismatch(scenario: &Scenario, lattice: &Lattice) -> Option<String> {
    let map = swarm_sim::GridMap::of(scenario);
    let off = |seen: f64, ours: f64, cell: f64| {
        let d = (seen - ours).rem_euclid(cell);
        d.min(cell - d) > 0.2 * cell
    };
    let [x, y] = map.origin_m;
    (off(lattice.origin_m[0], x, map.cell_x_m) || off(lattice.origin_m[1], y, map.cell_y_m)).then(|| {
        format!(
            "the robots hover on cells with a corner at ({:.3}, {:.3}) m, off the scenario's grid, whose corner is [motion] arena_origin_m = [{x:.3}, {y:.3}]: every pose is read into the wrong cell; set arena_origin_m to the arena's corner, or write a scenario for this swarm with `swarmtwin scenario from-bag`",
            lattice.origin_m[0], lattice.origin_m[1]
        )
    })
}

#[cfg(test)]
mod tests {
    use super::wrapped;

    #[test]
    fn take_offs_wrap_into_the_phase_range() {
        assert_eq!(wrapped(3.0, 6.0), 3.0);
        assert_eq!(wrapped(0.0, 4.0), 0.0);
        assert_eq!(wrapped(5.0, 6.0), -1.0);
        assert_eq!(wrapped(-1.5, 4.0), 2.5);
    }
}
