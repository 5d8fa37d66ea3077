//! Reading a swarm that does not hover onto cells (`timing = "sampled"`): at
//! each step every robot's nearest cell, walked as the grid world moves its
//! agents, so that a learner can follow the walk exactly: one move to a
//! 4-neighbour per agent and step, in id order, never onto a cell another
//! agent holds. A robot whose nearest cell is more than one move away takes
//! the move toward it (the larger offset first) and catches up over the next
//! steps; one whose way is held stays, or takes the other move toward it.
//! Both are counted, and the distance from each pose to its walked cell's
//! centre says how much the cells hide.

use swarm_sim::metric::Point;
use swarm_sim::{Cell, GridMap};

/// A walk and what it cost.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Walk {
    /// `[step][agent]`, every row's cells distinct.
    pub cells: Vec<Vec<Cell>>,
    /// Agent steps that ended off the pose's nearest cell because it lay more
    /// than one move away.
    pub catch_up: u64,
    /// Agent steps whose nearest cell, or the move toward it, another agent
    /// held (at the start: agents placed on the nearest free cell).
    pub held: u64,
    /// The largest number of moves an agent lagged behind its pose.
    pub max_lag: u32,
    /// Sum over agent steps of the distance from the pose to its walked cell's
    /// centre, metres.
    pub offset_sum_m: f64,
}

fn manhattan(a: Cell, b: Cell) -> u32 {
    u32::from(a.x.abs_diff(b.x)) + u32::from(a.y.abs_diff(b.y))
}

/// The free cell nearest `p` (by the distance from `p` to its centre),
/// searching outward from `from`.
fn nearest_free(map: &GridMap, p: Point, from: Cell, taken: &[Cell]) -> Cell {
    let reach = i16::try_from(map.width.max(map.height)).unwrap_or(i16::MAX);
    let mut best: Option<(f64, Cell)> = None;
    for r in 1..=reach {
        for dx in -r..=r {
            for dy in -r..=r {
                if dx.abs() != r && dy.abs() != r {
                    continue;
                }
                let c = Cell::new(from.x + dx, from.y + dy);
                if !map.contains(c) || taken.contains(&c) {
                    continue;
                }
                let (x, y) = map.centre(c);
                let d = (x - p[0]).hypot(y - p[1]);
                if best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, c));
                }
            }
        }
        if best.is_some() {
            break;
        }
    }
    best.map_or(from, |(_, c)| c)
}

/// The walk of `points` (`[step][agent]`, metres) on `map`.
pub(crate) fn walk(points: &[Vec<Point>], map: &GridMap) -> Walk {
    let mut out = Walk::default();
    let nearest = |p: &Point| map.cell_of(p[0], p[1]).unwrap_or(Cell::new(0, 0));
    for (step, row) in points.iter().enumerate() {
        let mut cells: Vec<Cell> = match out.cells.last() {
            Some(previous) => previous.clone(),
            None => Vec::with_capacity(row.len()),
        };
        for (agent, p) in row.iter().enumerate() {
            let target = nearest(p);
            if step == 0 {
                let placed = if cells.contains(&target) {
                    out.held += 1;
                    nearest_free(map, *p, target, &cells)
                } else {
                    target
                };
                cells.push(placed);
                continue;
            }
            let at = cells[agent];
            if at == target {
                continue;
            }
            let (dx, dy) = (target.x - at.x, target.y - at.y);
            let along_x = Cell::new(at.x + dx.signum(), at.y);
            let along_y = Cell::new(at.x, at.y + dy.signum());
            let mut options = [(dx != 0).then_some(along_x), (dy != 0).then_some(along_y)];
            if dy.abs() > dx.abs() {
                options.swap(0, 1);
            }
            let first = options.iter().flatten().next().copied();
            let free = options.into_iter().flatten().find(|c| !cells.contains(c));
            match free {
                Some(next) => {
                    if Some(next) != first {
                        out.held += 1;
                    }
                    cells[agent] = next;
                    if next != target {
                        out.catch_up += 1;
                        out.max_lag = out.max_lag.max(manhattan(next, target));
                    }
                }
                None => {
                    out.held += 1;
                    out.max_lag = out.max_lag.max(manhattan(at, target));
                }
            }
        }
        for (p, &c) in row.iter().zip(&cells) {
            let (x, y) = map.centre(c);
            out.offset_sum_m += (x - p[0]).hypot(y - p[1]);
        }
        out.cells.push(cells);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map() -> GridMap {
        GridMap {
            width: 6,
            height: 6,
            cell_x_m: 0.5,
            cell_y_m: 0.5,
            origin_m: [-1.5, -1.5],
        }
    }

    /// Centre of cell (x, y) of [`map`], metres.
    fn at(x: i16, y: i16) -> Point {
        [
            -1.5 + (f64::from(x) + 0.5) * 0.5,
            -1.5 + (f64::from(y) + 0.5) * 0.5,
        ]
    }

    #[test]
    fn a_robot_within_a_move_per_step_walks_its_nearest_cells() {
        let points = vec![
            vec![at(0, 0)],
            vec![[at(1, 0)[0] + 0.1, at(1, 0)[1]]],
            vec![at(1, 1)],
        ];
        let w = walk(&points, &map());
        assert_eq!(
            w.cells,
            vec![
                vec![Cell::new(0, 0)],
                vec![Cell::new(1, 0)],
                vec![Cell::new(1, 1)]
            ]
        );
        assert_eq!((w.catch_up, w.held, w.max_lag), (0, 0, 0));
        assert!((w.offset_sum_m - 0.1).abs() < 1e-9);
    }

    #[test]
    fn a_long_displacement_is_caught_up_one_move_a_step() {
        // Three cells right, then a step to catch up on: the larger offset first.
        let points = vec![
            vec![at(0, 0)],
            vec![at(3, 1)],
            vec![at(3, 1)],
            vec![at(3, 1)],
            vec![at(3, 1)],
        ];
        let w = walk(&points, &map());
        let xs: Vec<(i16, i16)> = w.cells.iter().map(|r| (r[0].x, r[0].y)).collect();
        assert_eq!(xs, vec![(0, 0), (1, 0), (2, 0), (3, 0), (3, 1)]);
        assert_eq!((w.catch_up, w.max_lag), (3, 3));
        // Every step is one move or none, as the grid world can follow.
        for pair in w.cells.windows(2) {
            assert!(manhattan(pair[0][0], pair[1][0]) <= 1);
        }
    }

    #[test]
    fn agents_never_share_a_cell() {
        // Both robots nearest the same cell at the start and later.
        let points = vec![
            vec![at(2, 2), [at(2, 2)[0] + 0.2, at(2, 2)[1]]],
            vec![at(3, 2), at(3, 2)],
            vec![at(3, 3), at(3, 3)],
        ];
        let w = walk(&points, &map());
        assert_eq!(w.cells[0], vec![Cell::new(2, 2), Cell::new(3, 2)]);
        for row in &w.cells {
            assert_ne!(row[0], row[1], "{:?}", w.cells);
        }
        assert!(w.held >= 2, "{w:?}");
    }
}
