//! Hand-written reference swarms, one per scenario: a sane controller that a lab
//! might write, against which the trained experts are measured.
//!
//! They see the whole state (every position, each agent's own visited cells),
//! which a policy acting on its observation cannot: the obstacle-avoidance explorer
//! in particular remembers where it has been, and a memoryless policy cannot.

use crate::env::{ACTION_DELTAS, Cell, VecEnv};
use crate::policy::Policy;
use crate::rng::Rng;
use crate::scenario::{RewardSpec, Scenario};

/// The scripted controller for a scenario's reward.
pub fn scripted_for(scenario: &Scenario) -> Box<dyn Policy + Send> {
    let cells = usize::from(scenario.grid.width) * usize::from(scenario.grid.height);
    match scenario.reward {
        RewardSpec::Aggregation { .. } => Box::new(ScriptedAggregation::default()),
        RewardSpec::Homing { .. } => Box::new(ScriptedHoming::default()),
        RewardSpec::ObstacleAvoidance { .. } => Box::new(ScriptedExplorer::new(cells)),
    }
}

/// The action that brings `from` one cell closer (Manhattan) to `to` through a cell
/// no other agent holds and, if `avoid` says so, that is not to be entered; the
/// longer axis first. Stop when already there or boxed in.
fn step_toward(env: &VecEnv, e: usize, from: Cell, to: Cell, avoid: impl Fn(Cell) -> bool) -> u8 {
    let (dx, dy) = (to.x - from.x, to.y - from.y);
    let along_x = (dx.signum(), 0);
    let along_y = (0, dy.signum());
    let order = if dx.abs() >= dy.abs() {
        [along_x, along_y]
    } else {
        [along_y, along_x]
    };
    for (sx, sy) in order {
        if sx == 0 && sy == 0 {
            continue;
        }
        let next = Cell::new(from.x + sx, from.y + sy);
        if env.on_grid(next) && env.occupant(e, next).is_none() && !avoid(next) {
            return from.action_to(next).unwrap_or(0);
        }
    }
    0
}

/// Aggregation: pick the tightest block of cells (2 x 2 for three agents) that the
/// swarm can reach with the least total travel, give each agent a cell of it, and
/// walk there. In a 2 x 2 block every pair is within 1.5 cells.
#[derive(Debug, Clone, Default)]
pub struct ScriptedAggregation {
    targets: Vec<Cell>,
    taken: Vec<bool>,
}

impl ScriptedAggregation {
    /// Assigns agents to the cells of the block at `origin` greedily (nearest free
    /// block cell, agents in id order); returns the total Manhattan travel.
    fn assign(&mut self, env: &VecEnv, e: usize, origin: Cell, side: i16) -> i32 {
        let n = env.n_agents();
        self.taken.clear();
        self.taken.resize((side * side) as usize, false);
        self.targets.clear();
        let mut cost = 0;
        for agent in 0..n {
            let at = env.cell(e, agent);
            let mut best = (i32::MAX, 0usize);
            for k in 0..(side * side) as usize {
                if self.taken[k] {
                    continue;
                }
                let c = Cell::new(origin.x + k as i16 % side, origin.y + k as i16 / side);
                let d = i32::from((c.x - at.x).abs() + (c.y - at.y).abs());
                if d < best.0 {
                    best = (d, k);
                }
            }
            self.taken[best.1] = true;
            let k = best.1 as i16;
            self.targets
                .push(Cell::new(origin.x + k % side, origin.y + k / side));
            cost += best.0;
        }
        cost
    }
}

impl Policy for ScriptedAggregation {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let (w, h) = env.grid();
        let side = ((n as f64).sqrt().ceil() as i16).clamp(1, w.min(h));
        for e in 0..env.n_envs() {
            let (sx, sy) = (0..n).fold((0i32, 0i32), |(sx, sy), a| {
                let c = env.cell(e, a);
                (sx + i32::from(c.x), sy + i32::from(c.y))
            });
            let centre = Cell::new(
                (sx as f32 / n as f32 - f32::from(side - 1) / 2.0).round() as i16,
                (sy as f32 / n as f32 - f32::from(side - 1) / 2.0).round() as i16,
            );
            let mut best: Option<(i32, Cell)> = None;
            for oy in centre.y - 2..=centre.y + 2 {
                for ox in centre.x - 2..=centre.x + 2 {
                    if ox < 0 || oy < 0 || ox + side > w || oy + side > h {
                        continue;
                    }
                    let origin = Cell::new(ox, oy);
                    let cost = self.assign(env, e, origin, side);
                    if best.is_none_or(|(c, _)| cost < c) {
                        best = Some((cost, origin));
                    }
                }
            }
            let origin = best.map_or(Cell::new(0, 0), |(_, o)| o);
            self.assign(env, e, origin, side);
            for agent in 0..n {
                let from = env.cell(e, agent);
                actions[e * n + agent] = step_toward(env, e, from, self.targets[agent], |_| false);
            }
        }
    }
}

/// Homing: stay on a home cell once there; otherwise head for the nearest home
/// that no agent holds or has already claimed this step.
#[derive(Debug, Clone, Default)]
pub struct ScriptedHoming {
    claimed: Vec<bool>,
}

impl Policy for ScriptedHoming {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        let homes: Vec<Cell> = env.fixed_cells().collect();
        for e in 0..env.n_envs() {
            self.claimed.clear();
            self.claimed
                .extend(homes.iter().map(|&h| env.occupant(e, h).is_some()));
            for agent in 0..n {
                let at = env.cell(e, agent);
                if homes.contains(&at) {
                    actions[e * n + agent] = 0;
                    continue;
                }
                let free = homes
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| !self.claimed[*k])
                    .min_by(|(_, a), (_, b)| {
                        env.distance(at, **a).total_cmp(&env.distance(at, **b))
                    });
                let target = match free {
                    Some((k, &home)) => {
                        self.claimed[k] = true;
                        home
                    }
                    // More agents than homes: wait beside the nearest one.
                    None => homes
                        .iter()
                        .copied()
                        .min_by(|a, b| env.distance(at, *a).total_cmp(&env.distance(at, *b)))
                        .unwrap_or(at),
                };
                actions[e * n + agent] = step_toward(env, e, at, target, |_| false);
            }
        }
    }
}

/// Obstacle avoidance: breadth-first search to the nearest cell this agent has not
/// visited, never through or onto an inactive UAV's cell or another agent; when
/// every reachable cell is visited, keep moving to a safe neighbour.
#[derive(Debug, Clone)]
pub struct ScriptedExplorer {
    parent: Vec<u32>,
    queue: Vec<u32>,
}

const UNSEEN: u32 = u32::MAX;

impl ScriptedExplorer {
    /// An explorer for grids of `cells` cells.
    pub fn new(cells: usize) -> Self {
        Self {
            parent: vec![UNSEEN; cells],
            queue: Vec::with_capacity(cells),
        }
    }

    fn first_step(&mut self, env: &VecEnv, e: usize, agent: usize) -> u8 {
        let (w, h) = env.grid();
        let cells = w as usize * h as usize;
        if self.parent.len() != cells {
            self.parent = vec![UNSEEN; cells];
        }
        let index = |c: Cell| c.y as usize * w as usize + c.x as usize;
        let cell_at = |i: u32| Cell::new((i % w as u32) as i16, (i / w as u32) as i16);
        let start = env.cell(e, agent);
        self.parent.fill(UNSEEN);
        self.queue.clear();
        self.parent[index(start)] = index(start) as u32;
        self.queue.push(index(start) as u32);
        let mut head = 0;
        let mut found = None;
        while head < self.queue.len() {
            let here = self.queue[head];
            head += 1;
            let c = cell_at(here);
            if c != start && !env.visited(e, agent, c) {
                found = Some(here);
                break;
            }
            for &(dx, dy) in &ACTION_DELTAS[1..] {
                let next = Cell::new(c.x + dx, c.y + dy);
                if !env.on_grid(next) || env.is_fixed(next) || env.occupant(e, next).is_some() {
                    continue;
                }
                let i = index(next);
                if self.parent[i] == UNSEEN {
                    self.parent[i] = here;
                    self.queue.push(i as u32);
                }
            }
        }
        if let Some(mut i) = found {
            while self.parent[i as usize] != index(start) as u32 {
                i = self.parent[i as usize];
            }
            return start.action_to(cell_at(i)).unwrap_or(0);
        }
        // Everything reachable is visited: any safe move costs the same as stopping.
        for (a, &(dx, dy)) in ACTION_DELTAS.iter().enumerate().skip(1) {
            let next = Cell::new(start.x + dx, start.y + dy);
            if env.on_grid(next) && !env.is_fixed(next) && env.occupant(e, next).is_none() {
                return a as u8;
            }
        }
        0
    }
}

impl Policy for ScriptedExplorer {
    fn act(&mut self, env: &VecEnv, _rngs: &mut [Rng], actions: &mut [u8]) {
        let n = env.n_agents();
        for e in 0..env.n_envs() {
            for agent in 0..n {
                actions[e * n + agent] = self.first_step(env, e, agent);
            }
        }
    }
}
