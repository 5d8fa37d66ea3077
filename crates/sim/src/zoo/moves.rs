//! Moves as the grid world will resolve them. Agents move one at a time in id
//! order, so an agent may enter a cell that an agent before it leaves this step
//! and may not enter one that an agent after it still holds: a [`Plan`] keeps
//! one environment's occupancy as the moves decided so far leave it.

use crate::env::{ACTION_DELTAS, Cell, VecEnv};

/// The cell one `action` away from `cell`.
pub(crate) fn ahead(cell: Cell, action: u8) -> Cell {
    let (dx, dy) = ACTION_DELTAS[usize::from(action)];
    Cell::new(cell.x + dx, cell.y + dy)
}

/// The move that undoes `action` (stop for stop).
pub(crate) fn reverse(action: u8) -> u8 {
    match action {
        1 => 2,
        2 => 1,
        3 => 4,
        4 => 3,
        _ => 0,
    }
}

/// The move along x (`axis` 0) or y (`axis` 1) in the direction of `sign`;
/// stop for a zero sign.
pub(crate) fn along(axis: u8, sign: i16) -> u8 {
    match (axis, sign.signum()) {
        (0, 1) => 1,
        (0, -1) => 2,
        (1, 1) => 3,
        (1, -1) => 4,
        _ => 0,
    }
}

/// One environment's occupancy during the planning of a step.
#[derive(Debug, Clone, Default)]
pub(crate) struct Plan {
    taken: Vec<bool>,
    width: usize,
    /// Scratch for [`Plan::route`]: each reached cell's predecessor, and the queue.
    parent: Vec<u32>,
    queue: Vec<u32>,
}

const UNSEEN: u32 = u32::MAX;

impl Plan {
    /// Starts planning environment `e` of `env` from where its agents stand.
    pub(crate) fn begin(&mut self, env: &VecEnv, e: usize) {
        let (w, h) = env.grid();
        self.width = w as usize;
        self.taken.clear();
        self.taken.resize(w as usize * h as usize, false);
        for agent in 0..env.n_agents() {
            let i = self.index(env.cell(e, agent));
            self.taken[i] = true;
        }
    }

    fn index(&self, c: Cell) -> usize {
        c.y as usize * self.width + c.x as usize
    }

    /// Whether a move into `cell` will succeed: on the grid and held by no agent.
    pub(crate) fn free(&self, env: &VecEnv, cell: Cell) -> bool {
        env.on_grid(cell) && !self.taken[self.index(cell)]
    }

    /// Records `action` from `from` as the grid world will resolve it (in id
    /// order, after every earlier agent's); returns where the agent ends up.
    pub(crate) fn commit(&mut self, env: &VecEnv, from: Cell, action: u8) -> Cell {
        let to = ahead(from, action);
        if action == 0 || !self.free(env, to) {
            return from;
        }
        let (i, j) = (self.index(from), self.index(to));
        self.taken[i] = false;
        self.taken[j] = true;
        to
    }

    /// The move that brings `from` one cell closer (Manhattan) to `to` through a
    /// free cell that `ok` accepts, the longer axis first; stop when already
    /// there or boxed in.
    pub(crate) fn toward(
        &self,
        env: &VecEnv,
        from: Cell,
        to: Cell,
        ok: impl Fn(Cell) -> bool,
    ) -> u8 {
        let (dx, dy) = (to.x - from.x, to.y - from.y);
        let order = if dx.abs() >= dy.abs() {
            [(0, dx), (1, dy)]
        } else {
            [(1, dy), (0, dx)]
        };
        for (axis, d) in order {
            let a = along(axis, d);
            if a != 0 && self.free(env, ahead(from, a)) && ok(ahead(from, a)) {
                return a;
            }
        }
        0
    }
}

impl Plan {
    /// Like [`Plan::toward`], but boxed in short of `to` it takes the first
    /// move of a shortest way round through free cells, where there is one.
    pub(crate) fn toward_or_around(&mut self, env: &VecEnv, from: Cell, to: Cell) -> u8 {
        match self.toward(env, from, to, |_| true) {
            0 if from != to => self.route(env, from, to).unwrap_or(0),
            a => a,
        }
    }

    /// The first move of a shortest path from `from` to `to` through free
    /// cells (`to` itself may be held: the path then ends beside it); `None`
    /// when no such path leaves `from`.
    pub(crate) fn route(&mut self, env: &VecEnv, from: Cell, to: Cell) -> Option<u8> {
        if !env.on_grid(to) {
            return None;
        }
        let w = self.width as u32;
        let cell_at = |i: u32| Cell::new((i % w) as i16, (i / w) as i16);
        let (start, goal) = (self.index(from) as u32, self.index(to) as u32);
        self.parent.clear();
        self.parent.resize(self.taken.len(), UNSEEN);
        self.queue.clear();
        self.parent[start as usize] = start;
        self.queue.push(start);
        let mut head = 0;
        while head < self.queue.len() && self.parent[goal as usize] == UNSEEN {
            let here = self.queue[head];
            head += 1;
            for a in 1..=4u8 {
                let next = ahead(cell_at(here), a);
                if !env.on_grid(next) {
                    continue;
                }
                let i = self.index(next);
                if self.parent[i] == UNSEEN && (!self.taken[i] || i as u32 == goal) {
                    self.parent[i] = here;
                    self.queue.push(i as u32);
                }
            }
        }
        if self.parent[goal as usize] == UNSEEN {
            return None;
        }
        let mut i = goal;
        while self.parent[i as usize] != start {
            i = self.parent[i as usize];
        }
        let first = cell_at(i);
        if !self.free(env, first) {
            return None;
        }
        from.action_to(first)
    }
}

/// Manhattan distance between two cells.
pub(crate) fn manhattan(a: Cell, b: Cell) -> i32 {
    i32::from((a.x - b.x).abs()) + i32::from((a.y - b.y).abs())
}
