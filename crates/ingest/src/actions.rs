//! Inferring the actions between consecutive cells, counting jumps and stays
//! that a blocked move would also explain.

use swarm_sim::{ACTION_DELTAS, Cell};

use super::Ingest;

/// `[step][agent]` actions (`None` for a jump) and whether each is an
/// ambiguous stay.
type Actions = (Vec<Vec<Option<u8>>>, Vec<Vec<bool>>);

impl Ingest<'_> {
    /// `[step][agent]`: the action from `cells[step]` to `cells[step + 1]`, `None`
    /// for a jump; and whether it is a stay that a blocked move also explains.
    pub(super) fn infer_actions(&mut self, cells: &[Vec<Cell>]) -> Actions {
        let mut actions = Vec::with_capacity(cells.len().saturating_sub(1));
        let mut ambiguous = Vec::with_capacity(actions.capacity());
        for pair in cells.windows(2) {
            let (before, after) = (&pair[0], &pair[1]);
            let mut row = Vec::with_capacity(before.len());
            let mut flags = Vec::with_capacity(before.len());
            for (i, (&from, &to)) in before.iter().zip(after).enumerate() {
                let action = from.action_to(to);
                let mut blocked = false;
                match action {
                    None => self.report.jumps += 1,
                    Some(0) => {
                        // Staying put is also what a blocked move does; moves
                        // resolve in id order, so lower ids block from where
                        // they went, higher ids from where they were.
                        blocked = ACTION_DELTAS[1..].iter().any(|&(dx, dy)| {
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
                row.push(action);
                flags.push(blocked);
            }
            actions.push(row);
            ambiguous.push(flags);
        }
        (actions, ambiguous)
    }
}
