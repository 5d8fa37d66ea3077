//! The mapping between grid cells and metres.

use crate::env::Cell;
use crate::scenario::Scenario;

/// Maps grid cells to metres and back.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridMap {
    /// Cells along x.
    pub width: u16,
    /// Cells along y.
    pub height: u16,
    /// Cell size along x, metres.
    pub cell_x_m: f64,
    /// Cell size along y, metres.
    pub cell_y_m: f64,
    /// The arena's corner of least x and y, world frame, metres.
    pub origin_m: [f64; 2],
}

impl GridMap {
    /// The mapping of a scenario: cell size = arena / grid.
    pub fn of(scenario: &Scenario) -> Self {
        let m = &scenario.motion;
        Self {
            width: scenario.grid.width,
            height: scenario.grid.height,
            cell_x_m: m.arena_x_m / f64::from(scenario.grid.width),
            cell_y_m: m.arena_y_m / f64::from(scenario.grid.height),
            origin_m: m.arena_origin_m,
        }
    }

    /// The centre of `cell`, metres: `origin + ((x + 0.5) * cell, (y + 0.5) * cell)`.
    pub fn centre(&self, cell: Cell) -> (f64, f64) {
        (
            self.origin_m[0] + (f64::from(cell.x) + 0.5) * self.cell_x_m,
            self.origin_m[1] + (f64::from(cell.y) + 0.5) * self.cell_y_m,
        )
    }

    /// Whether `cell` lies on the grid.
    pub fn contains(&self, cell: Cell) -> bool {
        cell.x >= 0 && cell.y >= 0 && cell.x < self.width as i16 && cell.y < self.height as i16
    }

    /// The cell containing (x, y) metres, clamped onto the grid; `None` for a
    /// non-finite position.
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<Cell> {
        if !(x_m.is_finite() && y_m.is_finite()) {
            return None;
        }
        let cx = ((x_m - self.origin_m[0]) / self.cell_x_m)
            .floor()
            .clamp(0.0, f64::from(self.width - 1));
        let cy = ((y_m - self.origin_m[1]) / self.cell_y_m)
            .floor()
            .clamp(0.0, f64::from(self.height - 1));
        Some(Cell::new(cx as i16, cy as i16))
    }
}
