//! Inferring the actions between consecutive cells, counting jumps and stays
//! that a blocked move would also explain.

use swarm_sim::{ACTION_DELTAS, Cell};

use super::Ingest;

impl Ingest<'_> {
    /// `[step][agent]`: the action from `cells[step]` to `cells[step + 1]`, `None`
    /// for a jump.
    pub(super) fn infer_actions(&mut self, cells: &[Vec<Cell>]) -> Vec<Vec<Option<u8>>> {
        cells
            .windows(2)
            .map(|pair| {
                let (before, after) = (&pair[0], &pair[1]);
                before
                    .iter()
                    .zip(after)
                    .enumerate()
                    .map(|(i, (&from, &to))| {
                        let action = from.action_to(to);
                        match action {
                            None => self.report.jumps += 1,
                            Some(0) => {
                                // Staying put is also what a blocked move does; moves
                                // resolve in id order, so lower ids block from where
                                // they went, higher ids from where they were.
                                let blocked = ACTION_DELTAS[1..].iter().any(|&(dx, dy)| {
                                    let c = Cell::new(from.x + dx, from.y + dy);
                                    !self.map.contains(c)
                                        || after[..i].contains(&c)
                                        || before[i + 1..].contains(&c)
                                });
                                if blocked {
                                    self.report.ambiguous_actions += 1;
                                }
                            }
                            Some(_) => {}
                        }
                        action
                    })
                    .collect()
            })
            .collect()
    }
}
