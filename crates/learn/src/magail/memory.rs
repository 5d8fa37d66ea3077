//! The learner memory: each discriminator's pool of expert rows, and the rows of
//! the learner's behaviour it trains against, kept across trainings (the newest
//! `learner_buffer` of each agent) within `learner_budget_mib` in all.

use super::Magail;

impl Magail {
    /// The expert feature rows discriminator `k` trains against.
    pub fn expert_pool(&self, k: usize) -> &[f32] {
        &self.expert[k.min(self.expert.len() - 1)][..]
    }

    /// Learner rows each agent may keep under `learner_budget_mib`.
    pub fn learner_cap_rows(&self) -> usize {
        let bytes = self.config.learner_budget_mib.saturating_mul(1 << 20);
        (bytes / (self.n_agents * self.input_dim * std::mem::size_of::<f32>()).max(1)).max(1)
    }

    /// Adds a rollout's discriminator inputs (`[t][lane][input]`, lane `l` being
    /// agent `l % n`) to each agent's rows, then keeps each agent's newest
    /// [`Magail::learner_cap_rows`].
    pub(super) fn remember(&mut self, steps: usize, lanes: usize, inputs: &[f32]) {
        let (fd, n) = (self.input_dim, self.n_agents);
        for t in 0..steps {
            for lane in 0..lanes {
                let i = t * lanes + lane;
                self.learner[lane % n].extend_from_slice(&inputs[i * fd..(i + 1) * fd]);
            }
        }
        let cap = self.learner_cap_rows() * fd;
        for rows in &mut self.learner {
            let excess = rows.len().saturating_sub(cap);
            rows.drain(..excess);
        }
    }

    /// After a discriminator training: each agent keeps its newest
    /// `learner_buffer` rows (none with 0).
    pub(super) fn keep_learner_buffer(&mut self) {
        let keep = self.config.learner_buffer * self.input_dim;
        for rows in &mut self.learner {
            let excess = rows.len().saturating_sub(keep);
            rows.drain(..excess);
        }
    }
}
