//! The pure lockstep planner: the control layer follows the cells the twin
//! stands in, the policy picks the next moves, and the goals that leave are
//! guarded (on the grid, one cell at most from each drone). No DDS here.

use nalgebra::Vector3;
use swarm_learn::eval::NeuralPolicy;
use swarm_learn::model::PolicyModel;
use swarm_sim::{Cell, GridMap, MotionWorld, Policy, Rng, Scenario, VecEnv};

/// The control layer in lockstep with the twin: the policy acts on the cells the
/// twin stands in; the next cells (moves resolved as the control layer resolves
/// them) become the goals.
pub struct Planner<'a> {
    env: VecEnv,
    planned: Option<VecEnv>,
    policy: NeuralPolicy<'a>,
    rngs: Vec<Rng>,
    actions: Vec<u8>,
}

impl<'a> Planner<'a> {
    /// A planner for `model` from the twin's cells `start`.
    pub fn new(
        scenario: &Scenario,
        model: &'a PolicyModel,
        start: &[Cell],
        seed: u64,
    ) -> anyhow::Result<Self> {
        let mut env = VecEnv::new(scenario, 1);
        env.reset_with(&[start.to_vec()])?;
        Ok(Self {
            actions: vec![0; env.n_agents()],
            env,
            planned: None,
            policy: NeuralPolicy::as_carded(model),
            rngs: vec![Rng::new(seed)],
        })
    }

    /// Whether the episode is over.
    pub fn done(&self) -> bool {
        self.env.done()
    }

    /// The next goal cells.
    pub fn plan(&mut self) -> anyhow::Result<Vec<Cell>> {
        self.policy
            .act(&self.env, &mut self.rngs, &mut self.actions);
        let mut next = self.env.clone();
        next.step(&self.actions)?;
        let cells = (0..next.n_agents()).map(|a| next.cell(0, a)).collect();
        self.planned = Some(next);
        Ok(cells)
    }

    /// Takes in where the twin ended up; returns whether it is where it was sent.
    pub fn arrived(&mut self, twin: &[Cell]) -> anyhow::Result<bool> {
        let Some(planned) = self.planned.take() else {
            return Ok(true);
        };
        let on_plan = (0..planned.n_agents()).all(|a| planned.cell(0, a) == twin[a]);
        if on_plan {
            self.env = planned;
        } else {
            // Follow the twin: the moves that explain where it went (blocked or
            // unexplained ones stay).
            let from: Vec<Cell> = (0..self.env.n_agents())
                .map(|a| self.env.cell(0, a))
                .collect();
            let actions: Vec<u8> = from
                .iter()
                .zip(twin)
                .map(|(a, b)| a.action_to(*b).unwrap_or(0))
                .collect();
            self.env.step(&actions)?;
        }
        Ok(on_plan)
    }
}

/// `cells` with every drone in a cell of its own: a drone whose cell an earlier
/// drone already has (two twin drones hovering in one cell, short of their start
/// cells) takes the nearest free cell on the grid, so a plan can start there.
pub fn distinct_cells(map: &GridMap, cells: &[Cell]) -> Vec<Cell> {
    let mut out: Vec<Cell> = Vec::with_capacity(cells.len());
    for &cell in cells {
        let free = |c: Cell, taken: &[Cell]| map.contains(c) && !taken.contains(&c);
        let chosen = if free(cell, &out) {
            cell
        } else {
            let reach = map.width.max(map.height) as i16;
            (1..=reach)
                .flat_map(|r| {
                    (-r..=r).flat_map(move |dy| {
                        (-r..=r)
                            .filter(move |dx| dx.abs() == r || dy.abs() == r)
                            .map(move |dx| Cell::new(cell.x + dx, cell.y + dy))
                    })
                })
                .find(|&c| free(c, &out))
                .unwrap_or(cell)
        };
        out.push(chosen);
    }
    out
}

/// The planner's next goals from where the twin stands: positions to send, and
/// how many goals [`safe_goals`] held.
pub fn next_goals(
    planner: &mut Planner<'_>,
    world: &MotionWorld,
    here: &[Cell],
) -> anyhow::Result<(Vec<Vector3<f64>>, usize)> {
    let (cells, replaced) = safe_goals(world.map(), here, &planner.plan()?);
    Ok((
        cells.iter().map(|&c| world.goal_position(c)).collect(),
        replaced,
    ))
}

/// Goal cells that are on the grid and at most one cell (a king's move) from
/// where each drone stands; anything else is replaced by the drone's own cell.
/// Returns the goals and how many were replaced (the planner's moves never
/// need it; this is the last line of defence before a command leaves).
pub fn safe_goals(map: &GridMap, from: &[Cell], to: &[Cell]) -> (Vec<Cell>, usize) {
    let mut replaced = 0;
    let goals = from
        .iter()
        .zip(to)
        .map(|(&a, &b)| {
            if map.contains(b) && (a.x - b.x).abs() <= 1 && (a.y - b.y).abs() <= 1 {
                b
            } else {
                replaced += 1;
                a
            }
        })
        .collect();
    (goals, replaced)
}

#[cfg(test)]
mod tests {
    use super::*;
    use swarm_models::shipped;

    /// Over many steps, with the twin sometimes not arriving, every goal the
    /// planner makes is on the grid, one cell at most from its drone, and inside
    /// the geofence.
    #[test]
    fn planned_goals_are_adjacent_and_inside_the_geofence() {
        for name in ["aggregation", "homing", "obstacle_avoidance"] {
            let scenario = Scenario::resolve(name).unwrap();
            let (model, _) = shipped::expert(name).unwrap();
            let world = MotionWorld::new(&scenario);
            let m = &scenario.motion;
            for seed in 0..5u64 {
                let start = swarm_twin::start_cells(&scenario, seed);
                let mut planner = Planner::new(&scenario, &model, &start, seed).unwrap();
                let mut here = start.clone();
                let mut step = 0u64;
                while !planner.done() {
                    let goals = planner.plan().unwrap();
                    let (safe, replaced) = safe_goals(world.map(), &here, &goals);
                    assert_eq!(replaced, 0, "{name}: {here:?} -> {goals:?}");
                    for c in &safe {
                        let p = world.goal_position(*c);
                        let [x0, x1, y0, y1] = m.arena_bounds();
                        let g = m.geofence_margin_m;
                        assert!(p.x >= x0 + g && p.x <= x1 - g);
                        assert!(p.y >= y0 + g && p.y <= y1 - g);
                    }
                    // Every seventh step the twin fails to move (a blocked drone).
                    if step % 7 != 3 {
                        here = safe;
                    }
                    planner.arrived(&here).unwrap();
                    step += 1;
                }
            }
        }
    }

    /// A twin that stays put is off plan, and the planner follows it: the next
    /// plan starts from where the twin stands.
    #[test]
    fn a_twin_that_stays_put_is_off_plan_and_followed() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let (model, _) = shipped::expert("aggregation").unwrap();
        let world = MotionWorld::new(&scenario);
        let start = swarm_twin::start_cells(&scenario, 3);
        let mut planner = Planner::new(&scenario, &model, &start, 3).unwrap();
        // Nothing planned yet: wherever the twin is counts as on plan.
        assert!(planner.arrived(&start).unwrap());
        let mut moved = false;
        while !planner.done() {
            let goals = planner.plan().unwrap();
            if goals != start {
                assert!(!planner.arrived(&start).unwrap(), "{goals:?}");
                moved = true;
                break;
            }
            assert!(planner.arrived(&start).unwrap());
        }
        assert!(moved, "the expert never moved from {start:?}");
        if !planner.done() {
            let (next, replaced) = next_goals(&mut planner, &world, &start).unwrap();
            assert_eq!(replaced, 0, "the plan left from where the twin stands");
            assert_eq!(next.len(), start.len());
        }
    }

    #[test]
    fn drones_sharing_a_cell_start_from_the_nearest_free_ones() {
        let map = MotionWorld::new(&Scenario::resolve("aggregation").unwrap())
            .map()
            .to_owned();
        let cells = [
            Cell::new(0, 0),
            Cell::new(0, 0),
            Cell::new(5, 5),
            Cell::new(0, 0),
        ];
        let out = distinct_cells(&map, &cells);
        assert_eq!(out[0], Cell::new(0, 0));
        assert_eq!(out[2], Cell::new(5, 5));
        for (i, c) in out.iter().enumerate() {
            assert!(c.x >= 0 && c.y >= 0, "{c:?} off the grid");
            assert!(c.x.max(c.y) <= 1 || i == 2, "{c:?} not next to (0, 0)");
            assert!(!out[..i].contains(c), "{out:?}");
        }
        // Distinct cells stay as they are.
        let apart = [Cell::new(1, 2), Cell::new(3, 4), Cell::new(9, 9)];
        assert_eq!(distinct_cells(&map, &apart), apart);
    }

    #[test]
    fn unsafe_goals_are_held() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let map = GridMap::of(&scenario);
        let from = [Cell::new(0, 0), Cell::new(5, 5)];
        let (goals, replaced) = safe_goals(&map, &from, &[Cell::new(2, 0), Cell::new(-1, 5)]);
        assert_eq!(replaced, 2);
        assert_eq!(goals, from);
    }
}
