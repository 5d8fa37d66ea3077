//! The paper's per-scenario figures: Figure 1 (motion-layer traces of expert,
//! learner and random swarm) and Figure 4 (coverage heat maps of expert and
//! learner), all from the same dataset starts.

use std::path::Path;

use anyhow::Context;
use swarm_learn::eval::NeuralPolicy;
use swarm_learn::model::PolicyModel;
use swarm_sim::motion::fly_cells;
use swarm_sim::tracks::visit_counts;
use swarm_sim::{
    Cell, GridMap, Init, MotionWorld, Policy, RandomPolicy, Scenario, Track, run_episodes,
};

use super::EVAL_SEED;
use super::runner::Bench;
use swarm_figures::charts::{HeatMap, TracePanel, heat_maps, marks, traces};

/// Cell visits of `episodes` episodes of `policy` from `init`.
fn visits(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    init: &Init,
    episodes: usize,
) -> anyhow::Result<Vec<u32>> {
    let tracks: Vec<Track> = run_episodes(scenario, policy, episodes, EVAL_SEED, init, true)?
        .into_iter()
        .filter_map(|e| e.cells)
        .collect();
    Ok(visit_counts(scenario, &tracks))
}

/// Every drone's motion-layer positions over one episode of `policy` from `init`.
fn trace(
    scenario: &Scenario,
    policy: &mut dyn Policy,
    init: &Init,
) -> anyhow::Result<Vec<Vec<(f64, f64)>>> {
    let ep = run_episodes(scenario, policy, 1, EVAL_SEED, init, true)?;
    let cells = ep
        .into_iter()
        .next()
        .and_then(|e| e.cells)
        .context("the traced episode recorded no cells")?;
    let mut world = MotionWorld::new(scenario);
    let t = fly_cells(&mut world, &cells)?;
    Ok((0..t.n_drones)
        .map(|d| {
            t.positions
                .iter()
                .skip(d)
                .step_by(t.n_drones)
                .map(|p| (p.x, p.y))
                .collect()
        })
        .collect())
}

/// Figures 1 and 4 for one scenario: traces and coverage of expert, learner
/// (and, for traces, random) from the same starts.
pub(super) fn scenario_figures(
    bench: &Bench,
    learner: &PolicyModel,
    out: &Path,
) -> anyhow::Result<()> {
    let s = &bench.scenario;
    let map = GridMap::of(s);
    let marks_cells = marks(s);
    let maps = vec![
        HeatMap {
            title: "expert".into(),
            width: s.grid.width,
            height: s.grid.height,
            counts: visits(s, bench.demonstrator_policy()?.as_mut(), &bench.dataset, 10)?,
            marks: marks_cells.clone(),
        },
        HeatMap {
            title: "MA-GAIL learner".into(),
            width: s.grid.width,
            height: s.grid.height,
            counts: visits(s, &mut NeuralPolicy::as_carded(learner), &bench.dataset, 10)?,
            marks: marks_cells.clone(),
        },
    ];
    heat_maps(
        &out.join(format!("fig4_coverage_{}.png", s.name)),
        &format!("{}: cells visited in 10 episodes", s.name),
        &maps,
    )?;
    let metre_marks: Vec<(f64, f64, &'static str)> = marks_cells
        .iter()
        .map(|&(x, y, m)| {
            let (cx, cy) = map.centre(Cell::new(x as i16, y as i16));
            (cx, cy, m)
        })
        .collect();
    let panels = vec![
        TracePanel {
            title: "expert".into(),
            tracks: trace(s, bench.demonstrator_policy()?.as_mut(), &bench.dataset)?,
            marks: metre_marks.clone(),
        },
        TracePanel {
            title: "MA-GAIL learner".into(),
            tracks: trace(s, &mut NeuralPolicy::as_carded(learner), &bench.dataset)?,
            marks: metre_marks.clone(),
        },
        TracePanel {
            title: "random".into(),
            tracks: trace(s, &mut RandomPolicy, &bench.dataset)?,
            marks: metre_marks,
        },
    ];
    traces(
        &out.join(format!("fig1_traces_{}.png", s.name)),
        &format!(
            "{}: motion-layer positions over one 300 s episode (dot: start)",
            s.name
        ),
        s.motion.arena_bounds(),
        &panels,
    )
}
