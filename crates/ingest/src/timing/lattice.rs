//! The grid a swarm flies on, from where its robots hover: hover positions
//! cluster at cell centres `(i + 0.5) * cell` from the arena's corner at (0, 0),
//! so the gaps between clusters are whole numbers of cells. Its width and
//! height can then grow to hold everywhere the robots were
//! ([`Lattice::covering`]): a robot that leaves its start cell at once never
//! hovers there.

use serde::Serialize;

/// A grid of cells from the arena's corner at (0, 0).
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
}

/// Cells from 0 up to the one holding `max`, at least one.
fn cells_to(max: f64, cell: f64) -> u16 {
    let n = (max / cell).floor() + 1.0;
    if n.is_finite() {
        n.clamp(1.0, f64::from(u16::MAX)) as u16
    } else {
        1
    }
}

impl Lattice {
    /// This lattice grown (never shrunk) to hold the cells of an extent (min x,
    /// max x, min y, max y, metres; the maxima count).
    pub fn covering(mut self, extent_m: [f64; 4]) -> Self {
        if extent_m[1].is_finite() {
            self.width = self.width.max(cells_to(extent_m[1], self.cell_x_m));
        }
        if extent_m[3].is_finite() {
            self.height = self.height.max(cells_to(extent_m[3], self.cell_y_m));
        }
        self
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

/// Whether every centre lies at `(i + 0.5) * cell`.
fn aligned(centres: &[f64], cell: f64) -> bool {
    centres.iter().all(|&c| {
        let r = c / cell - 0.5;
        r >= -ALIGN_TOLERANCE && (r - r.round()).abs() <= ALIGN_TOLERANCE
    })
}

/// The least-squares cell of centres at `(i + 0.5) * cell`, from about `cell`.
fn fitted_cell(centres: &[f64], cell: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for &c in centres {
        let k = (c / cell - 0.5).round() + 0.5;
        num += k * c;
        den += k * k;
    }
    if den > 0.0 { num / den } else { cell }
}

/// One axis's cell size: the smallest gap between clusters, or a whole
/// fraction of it (1 to 4) on which every centre lies at a half cell.
enum Axis {
    /// Cells of this size, metres.
    Cell(f64),
    /// One cluster only: the cell cannot be told from this axis alone.
    Single(f64),
    /// No hover positions.
    Empty,
    /// The clusters lie on a grid of `cell` whose centres are not at half cells.
    Offset { cell: f64, offset: f64 },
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
    for n in 1..=4 {
        let cell = base / f64::from(n);
        if aligned(&centres, cell) {
            let refined = fitted_cell(&centres, cell);
            if aligned(&centres, refined) {
                return Axis::Cell(refined);
            }
        }
    }
    Axis::Offset {
        cell: base,
        offset: centres[0].rem_euclid(base),
    }
}

/// The lattice of `hovers` (x, y and how long, seconds), or why there is none.
pub fn infer_lattice(hovers: &[([f64; 3], f64)]) -> Result<Lattice, String> {
    let xs = hovers.iter().map(|(p, w)| (p[0], *w)).collect();
    let ys = hovers.iter().map(|(p, w)| (p[1], *w)).collect();
    let (ax, ay) = (axis(xs), axis(ys));
    let single_ok = |c: f64, cell: f64| aligned(&[c], cell).then_some(cell);
    let (cx, cy) = match (&ax, &ay) {
        (Axis::Cell(x), Axis::Cell(y)) => (*x, *y),
        (Axis::Cell(x), Axis::Single(c)) => (
            *x,
            single_ok(*c, *x).ok_or_else(|| offset_problem("y", *x, *c))?,
        ),
        (Axis::Single(c), Axis::Cell(y)) => (
            single_ok(*c, *y).ok_or_else(|| offset_problem("x", *y, *c))?,
            *y,
        ),
        (Axis::Empty, _) | (_, Axis::Empty) => {
            return Err("no robot ever hovered (every pose was part of a move)".into());
        }
        (Axis::Single(_), Axis::Single(_)) => {
            return Err("the robots hovered at one position only, so the cell size cannot be told; record the swarm moving between cells".into());
        }
        (Axis::Offset { cell, offset }, _) => return Err(offset_problem("x", *cell, *offset)),
        (_, Axis::Offset { cell, offset }) => return Err(offset_problem("y", *cell, *offset)),
    };
    let extent = |i: usize| {
        hovers
            .iter()
            .map(|(p, _)| p[i])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    Ok(Lattice {
        cell_x_m: cx,
        cell_y_m: cy,
        width: cells_to(extent(0), cx),
        height: cells_to(extent(1), cy),
    })
}

fn offset_problem(axis: &str, cell: f64, at: f64) -> String {
    format!(
        "along {axis} the robots hover on a grid of {cell:.3} m whose cell centres are not at (i + 0.5) * {cell:.3} m from 0 (one lies at {at:.3} m): the arena does not start at (0, 0); shift the poses so that its corner is the origin"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hover(x: f64, y: f64) -> ([f64; 3], f64) {
        ([x, y, 0.5], 2.0)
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
    fn an_offset_grid_is_refused_with_a_reason() {
        let hovers = [hover(1.0, 0.15), hover(1.3, 0.45), hover(1.6, 0.75)];
        let err = infer_lattice(&hovers).unwrap_err();
        assert!(err.contains("along x") && err.contains("(0, 0)"), "{err}");
        assert!(infer_lattice(&[]).is_err());
        assert!(infer_lattice(&[hover(0.15, 0.15)]).is_err());
    }
}
