//! The grid a swarm flies on, from where its robots hover: hover positions
//! cluster at cell centres, `corner + (i + 0.5) * cell`, so the gaps between
//! clusters are whole numbers of cells and the clusters' phase gives the
//! corner. The corner is found in any frame: at the origin, as most simulators
//! lay an arena out, centred on it, as Crazyswarm2 does, or anywhere else. Its
//! width and height then grow to hold everywhere the robots were
//! ([`Lattice::covering`]): a robot that leaves its start cell at once never
//! hovers there.

use serde::Serialize;

/// A grid of cells in the world frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lattice {
    /// Cell size along x, metres.
    pub cell_x_m: f64,
    /// Cell size along y, metres.
    pub cell_y_m: f64,
    /// Cells along x: up to the farthest column a robot hovered in, or (from
    /// [`TimingEstimate::lattice`](super::TimingEstimate::lattice) and the
    /// survey) a robot's pose lay in.
    pub width: u16,
    /// Cells along y: as `width`, the farthest row.
    pub height: u16,
    /// The corner of cell (0, 0), the arena's corner of least x and y, in the
    /// world frame, metres: the world's origin when the cells' centres lie at
    /// `(i + 0.5) * cell` and no robot was seen below it; else the corner of
    /// the lowest column and row seen.
    pub origin_m: [f64; 2],
}

/// Cells from `corner` up to the one holding `max`, at least one.
fn cells_to(max: f64, corner: f64, cell: f64) -> u16 {
    let n = ((max - corner) / cell).floor() + 1.0;
    if n.is_finite() {
        n.clamp(1.0, f64::from(u16::MAX)) as u16
    } else {
        1
    }
}

/// The corner of the lattice `phase + k * cell` at or below `min`, where
/// `phase` lies in `[0, cell)`; a corner through the origin (phase 0) stays at
/// the origin unless something lies below it.
fn corner_below(min: f64, phase: f64, cell: f64) -> f64 {
    let k = ((min - phase) / cell).floor();
    let corner = phase + k * cell;
    if phase == 0.0 {
        corner.min(0.0)
    } else {
        corner
    }
}

impl Lattice {
    /// This lattice grown (never shrunk) to hold the cells of an extent (min x,
    /// max x, min y, max y, metres; the maxima count): widened towards the
    /// maxima, and its corner moved down by whole cells below the minima.
    pub fn covering(mut self, extent_m: [f64; 4]) -> Self {
        let grow = |corner: &mut f64, size: &mut u16, cell: f64, min: f64, max: f64| {
            if min.is_finite() && min < *corner {
                let shift = ((*corner - min) / cell).ceil();
                *corner -= shift * cell;
                *size = size.saturating_add(shift.min(f64::from(u16::MAX)) as u16);
            }
            if max.is_finite() {
                *size = (*size).max(cells_to(max, *corner, cell));
            }
        };
        let [x, y] = &mut self.origin_m;
        grow(x, &mut self.width, self.cell_x_m, extent_m[0], extent_m[1]);
        grow(y, &mut self.height, self.cell_y_m, extent_m[2], extent_m[3]);
        self
    }

    /// The cell holding a position (metres), if it lies on the lattice.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<[u16; 2]> {
        let index = |v: f64, corner: f64, cell: f64, size: u16| {
            let i = ((v - corner) / cell).floor();
            (i >= 0.0 && i < f64::from(size)).then_some(i as u16)
        };
        Some([
            index(x, self.origin_m[0], self.cell_x_m, self.width)?,
            index(y, self.origin_m[1], self.cell_y_m, self.height)?,
        ])
    }
}

/// Hover positions closer than this along an axis are one cluster, metres.
const MERGE_M: f64 = 0.02;
/// A cluster centre within this fraction of a cell of a cell centre lies on it.
const ALIGN_TOLERANCE: f64 = 0.15;

/// Cluster centres along one axis of `(value, weight)`: runs of sorted values
/// closer than [`MERGE_M`], each its weighted median; clusters lighter than a
/// fifth of the median cluster (a robot that paused mid-move) are left out.
fn clusters(mut values: Vec<(f64, f64)>) -> Vec<f64> {
    values.retain(|v| v.0.is_finite() && v.1.is_finite() && v.1 > 0.0);
    values.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    for v in values {
        match runs.last_mut() {
            Some(run) if run.last().is_some_and(|l| v.0 - l.0 <= MERGE_M) => run.push(v),
            _ => runs.push(vec![v]),
        }
    }
    let mut weights: Vec<f64> = runs.iter().map(|r| r.iter().map(|v| v.1).sum()).collect();
    weights.sort_by(f64::total_cmp);
    let median = weights.get(weights.len() / 2).copied().unwrap_or(0.0);
    runs.iter()
        .filter(|r| r.iter().map(|v| v.1).sum::<f64>() >= 0.2 * median)
        .filter_map(|r| {
            let total: f64 = r.iter().map(|v| v.1).sum();
            let mut below = 0.0;
            r.iter().find_map(|v| {
                below += v.1;
                (below >= 0.5 * total).then_some(v.0)
            })
        })
        .collect()
}

/// Each centre's whole number of cells from the first, if every centre lies
/// within [`ALIGN_TOLERANCE`] of one.
fn steps_from_first(centres: &[f64], cell: f64) -> Option<Vec<f64>> {
    let first = *centres.first()?;
    centres
        .iter()
        .map(|&c| {
            let k = (c - first) / cell;
            ((k - k.round()).abs() <= ALIGN_TOLERANCE).then_some(k.round())
        })
        .collect()
}

/// The least-squares line `centre = first + k * cell` through centres `k`
/// whole cells apart: `(cell, first)`.
fn fitted(centres: &[f64], ks: &[f64]) -> Option<(f64, f64)> {
    let n = centres.len() as f64;
    let (mk, mc) = (ks.iter().sum::<f64>() / n, centres.iter().sum::<f64>() / n);
    let (mut num, mut den) = (0.0, 0.0);
    for (&k, &c) in ks.iter().zip(centres) {
        num += (k - mk) * (c - mc);
        den += (k - mk) * (k - mk);
    }
    (den > 0.0).then(|| {
        let cell = num / den;
        (cell, mc - cell * mk)
    })
}

/// Where a lattice of `cell` through the cell centre `centre` puts its
/// corners, in `[0, cell)`: 0 when the centres lie at `(i + 0.5) * cell`
/// (within [`ALIGN_TOLERANCE`]).
fn phase_of(centre: f64, cell: f64) -> f64 {
    let phase = (centre - 0.5 * cell).rem_euclid(cell);
    if phase <= ALIGN_TOLERANCE * cell || phase >= (1.0 - ALIGN_TOLERANCE) * cell {
        0.0
    } else {
        phase
    }
}

/// One axis's cells: the smallest gap between clusters, or a whole fraction
/// of it (1 to 4), on which every centre lies: the largest, unless only half
/// of it puts the centres at `(i + 0.5) * cell` from the world's origin (robots
/// seen in alternate columns of an arena cornered there). Finer fractions
/// always fit a third or a quarter of an offset grid, so they do not count.
enum Axis {
    /// Cells of `cell` metres whose corners lie at `phase + k * cell`, the
    /// lowest cluster at `low`.
    Cell { cell: f64, phase: f64, low: f64 },
    /// One cluster only: the cell cannot be told from this axis alone.
    Single(f64),
    /// No hover positions.
    Empty,
    /// The clusters lie on no regular grid.
    Irregular { clusters: Vec<f64> },
}

fn axis(values: Vec<(f64, f64)>) -> Axis {
    let centres = clusters(values);
    match centres.len() {
        0 => return Axis::Empty,
        1 => return Axis::Single(centres[0]),
        _ => {}
    }
    let base = centres
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let fits = (1..=4).filter_map(|n| {
        let ks = steps_from_first(&centres, base / f64::from(n))?;
        let (cell, first) = fitted(&centres, &ks)?;
        (cell > 0.0 && steps_from_first(&centres, cell).as_deref() == Some(&ks[..])).then(|| {
            let cell = Axis::Cell {
                cell,
                phase: phase_of(first, cell),
                low: centres[0],
            };
            (n, cell)
        })
    });
    let mut fits: Vec<(u32, Axis)> = fits.collect();
    let at_origin = |a: &Axis| matches!(a, Axis::Cell { phase, .. } if *phase == 0.0);
    let chosen = match fits.first() {
        Some((_, a)) if at_origin(a) => 0,
        _ => fits
            .iter()
            .position(|(n, a)| *n == 2 && at_origin(a))
            .unwrap_or(0),
    };
    if fits.is_empty() {
        Axis::Irregular { clusters: centres }
    } else {
        fits.swap_remove(chosen).1
    }
}

/// The lattice of `hovers` (x, y and how long, seconds), or why there is none.
pub fn infer_lattice(hovers: &[([f64; 3], f64)]) -> Result<Lattice, String> {
    let xs = hovers.iter().map(|(p, w)| (p[0], *w)).collect();
    let ys = hovers.iter().map(|(p, w)| (p[1], *w)).collect();
    let (ax, ay) = (axis(xs), axis(ys));
    // A single cluster takes the other axis's cell (square cells).
    let single = |c: f64, cell: f64| (cell, phase_of(c, cell), c);
    let ((cx, px, lx), (cy, py, ly)) = match (&ax, &ay) {
        (
            Axis::Cell { cell, phase, low },
            Axis::Cell {
                cell: c2,
                phase: p2,
                low: l2,
            },
        ) => ((*cell, *phase, *low), (*c2, *p2, *l2)),
        (Axis::Cell { cell, phase, low }, Axis::Single(c)) => {
            ((*cell, *phase, *low), single(*c, *cell))
        }
        (Axis::Single(c), Axis::Cell { cell, phase, low }) => {
            (single(*c, *cell), (*cell, *phase, *low))
        }
        (Axis::Empty, _) | (_, Axis::Empty) => {
            return Err("no robot ever hovered between moves (every pose was part of a move): the swarm does not move cell to cell, as a flock or a formation flying in continuous space does; swarmtwin learns swarms that hover between moves, and reading a continuous one onto cells is not built".into());
        }
        (Axis::Single(_), Axis::Single(_)) => {
            return Err("the robots hovered at one position only, so the cell size cannot be told; record the swarm moving between cells".into());
        }
        (Axis::Irregular { clusters }, _) => return Err(irregular("x", clusters)),
        (_, Axis::Irregular { clusters }) => return Err(irregular("y", clusters)),
    };
    let extent = |i: usize| {
        hovers
            .iter()
            .map(|(p, _)| p[i])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let (ox, oy) = (corner_below(lx, px, cx), corner_below(ly, py, cy));
    Ok(Lattice {
        cell_x_m: cx,
        cell_y_m: cy,
        width: cells_to(extent(0), ox, cx),
        height: cells_to(extent(1), oy, cy),
        origin_m: [ox, oy],
    })
}

fn irregular(axis: &str, clusters: &[f64]) -> String {
    let shown: Vec<String> = clusters.iter().take(6).map(|c| format!("{c:.3}")).collect();
    format!(
        "along {axis} the robots hover at {} places ({}{} m) that lie on no regular grid: the swarm does not move cell to cell (a flock or a formation in continuous space), or its cells are uneven; swarmtwin learns swarms that hover on cells between moves",
        clusters.len(),
        shown.join(", "),
        if clusters.len() > shown.len() {
            ", ..."
        } else {
            ""
        }
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover(x: f64, y: f64) -> ([f64; 3], f64) {
        ([x, y, 0.5], 2.0)
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn cells_are_found_from_gaps_with_noise() {
        let mut hovers = Vec::new();
        for (i, j) in [(0, 1), (1, 3), (3, 3), (4, 0), (7, 2)] {
            for k in 0..5 {
                let noise = 0.001 * f64::from(k - 2);
                hovers.push(hover(
                    0.3 * (f64::from(i) + 0.5) + noise,
                    0.4 * (f64::from(j) + 0.5) - noise,
                ));
            }
        }
        let l = infer_lattice(&hovers).unwrap();
        assert!((l.cell_x_m - 0.3).abs() < 0.002, "{l:?}");
        assert!((l.cell_y_m - 0.4).abs() < 0.002, "{l:?}");
        assert_eq!((l.width, l.height), (8, 4));
        assert_eq!(l.origin_m, [0.0, 0.0]);
    }

    #[test]
    fn alternate_columns_still_give_the_cell() {
        // Only columns 1 and 3 (gap two cells) and rows 0, 1.
        let hovers = [hover(0.45, 0.15), hover(1.05, 0.45), hover(0.45, 0.45)];
        let l = infer_lattice(&hovers).unwrap();
        assert!((l.cell_x_m - 0.3).abs() < 1e-9, "{l:?}");
        assert_eq!(l.width, 4);
        // A pose in column 5 and row 3 widens it; a smaller extent does not
        // shrink it.
        let wider = l.clone().covering([0.1, 1.52, 0.0, 0.95]);
        assert_eq!((wider.width, wider.height), (6, 4));
        assert_eq!(l.clone().covering([0.0, 0.2, 0.0, 0.1]), l);
        assert_eq!(l.clone().covering([f64::NAN; 4]), l);
    }

    #[test]
    fn a_centred_arena_is_found_with_its_corner() {
        // Crazyswarm2's 3 m arena centred on the origin, cells of 0.3 m: the
        // robots hovered in columns 0, 4 and 9 and rows 2, 5 and 7.
        let c = |i: i32| -1.5 + 0.3 * (f64::from(i) + 0.5);
        let hovers = [hover(c(0), c(2)), hover(c(4), c(5)), hover(c(9), c(7))];
        let l = infer_lattice(&hovers).unwrap();
        assert!(close(l.cell_x_m, 0.3) && close(l.cell_y_m, 0.3), "{l:?}");
        assert!(
            close(l.origin_m[0], -1.5) && close(l.origin_m[1], -0.9),
            "{l:?}"
        );
        assert_eq!((l.width, l.height), (10, 6));
        assert_eq!(l.cell_of(c(4), c(5)), Some([4, 3]));
        // A pose in row 0 moves the corner down by two cells.
        let lower = l.clone().covering([c(0), c(9), c(0), c(7)]);
        assert!(close(lower.origin_m[1], -1.5), "{lower:?}");
        assert_eq!(lower.height, 8);
        assert_eq!(lower.cell_of(c(4), c(5)), Some([4, 5]));
    }

    #[test]
    fn an_offset_arena_is_found_with_its_corner() {
        // The corner at (0.7, -2.1): a third of a cell off along x.
        let c = |o: f64, i: i32| o + 0.3 * (f64::from(i) + 0.5);
        let hovers = [
            hover(c(0.7, 1), c(-2.1, 0)),
            hover(c(0.7, 2), c(-2.1, 3)),
            hover(c(0.7, 6), c(-2.1, 1)),
        ];
        let l = infer_lattice(&hovers).unwrap();
        assert!(
            close(l.origin_m[0], 1.0) && close(l.origin_m[1], -2.1),
            "{l:?}"
        );
        assert_eq!((l.width, l.height), (6, 4));
        assert_eq!(l.cell_of(c(0.7, 2), c(-2.1, 3)), Some([1, 3]));
        assert_eq!(l.cell_of(0.0, 0.0), None);
    }

    #[test]
    fn hovers_on_no_grid_are_refused_with_a_reason() {
        let hovers = [hover(0.15, 0.15), hover(0.45, 0.45), hover(1.10, 0.75)];
        let err = infer_lattice(&hovers).unwrap_err();
        assert!(
            err.contains("along x") && err.contains("no regular grid"),
            "{err}"
        );
        assert!(infer_lattice(&[]).is_err());
        assert!(infer_lattice(&[hover(0.15, 0.15)]).is_err());
    }
}
