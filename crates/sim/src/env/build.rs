//! Building a [`VecEnv`] from a scenario: the distance tables, the fixed
//! entities' cells and the zeroed per-agent arrays.

use super::{Reward, VecEnv};
use crate::scenario::Scenario;

/// Euclidean distances between cells, `euclid(dx, dy)`, and the same divided by
/// the grid's diagonal and negated, both indexed `dx * height + dy` (dx, dy >= 0).
fn distance_tables(w: u16, h: u16) -> (Vec<f32>, Vec<f32>) {
    let (wi, hi) = (usize::from(w), usize::from(h));
    let diagonal = (f32::from(w - 1).powi(2) + f32::from(h - 1).powi(2)).sqrt();
    let mut dist = vec![0.0; wi * hi];
    for dx in 0..wi {
        for dy in 0..hi {
            dist[dx * hi + dy] = ((dx * dx + dy * dy) as f32).sqrt();
        }
    }
    let neg_norm_dist = dist.iter().map(|d| -d / diagonal).collect();
    (dist, neg_norm_dist)
}

/// The fixed entities' columns and rows, in id order, and for each cell of the
/// grid whether one of them stands on it.
fn fixed_tables(scenario: &Scenario) -> (Vec<i16>, Vec<i16>, Vec<bool>) {
    let wi = usize::from(scenario.grid.width);
    let hi = usize::from(scenario.grid.height);
    let (fixed_x, fixed_y): (Vec<i16>, Vec<i16>) =
        scenario.entity_cells().map(|c| (c.x, c.y)).unzip();
    let mut fixed_cell = vec![false; wi * hi];
    for (&fx, &fy) in fixed_x.iter().zip(&fixed_y) {
        fixed_cell[fy as usize * wi + fx as usize] = true;
    }
    (fixed_x, fixed_y, fixed_cell)
}

impl VecEnv {
    /// `n_envs` copies of `scenario`, all agents parked until the first reset.
    pub fn new(scenario: &Scenario, n_envs: usize) -> Self {
        let n_agents = scenario.n_agents();
        let n_fixed = scenario.n_fixed();
        let (w, h) = (scenario.grid.width, scenario.grid.height);
        let (wi, hi) = (usize::from(w), usize::from(h));
        let (dist, neg_norm_dist) = distance_tables(w, h);
        let (fixed_x, fixed_y, fixed_cell) = fixed_tables(scenario);
        let words = (wi * hi).div_ceil(64);
        let slots = n_envs * n_agents;
        Self {
            n_envs,
            n_agents,
            n_fixed,
            width: w as i16,
            height: h as i16,
            range: scenario.agents.perception_range.min(i16::MAX as u16) as i16,
            steps: scenario.episode.steps,
            t: scenario.episode.steps,
            reward: Reward::of(&scenario.reward),
            sort_agents: scenario.features.sort_agents,
            nearest: scenario.agents.observe_nearest.map(usize::from),
            candidates: Vec::with_capacity(n_agents + n_fixed),
            obs_dim: scenario.obs_dim(),
            cue_offset: scenario.entity_obs_dim(),
            memory: scenario.agents.memory.clone(),
            last_move: vec![0; slots],
            cue_scratch: Vec::new(),
            feat_dim: scenario.feature_dim(),
            state_dim: scenario.state_dim(),
            inv_x: 1.0 / f32::from(w - 1),
            inv_y: 1.0 / f32::from(h - 1),
            neg_norm_dist,
            dist,
            fixed_x,
            fixed_y,
            fixed_cell,
            x: vec![0; slots],
            y: vec![0; slots],
            occupancy: vec![0; n_envs * wi * hi],
            visited: vec![0; slots * words],
            words,
            obs: vec![0.0; slots * scenario.obs_dim()],
            features: vec![0.0; slots * scenario.feature_dim()],
            state: vec![0.0; n_envs * scenario.state_dim()],
            rewards: vec![0.0; slots],
            returns: vec![0.0; slots],
        }
    }
}
