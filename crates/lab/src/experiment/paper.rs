//! `swarmtwin experiment paper`: MA-GAIL (with this project's and the paper's
//! settings), BC and PS-AIRL beside the expert and the random swarm, and the
//! paper's Figures 1 to 4.

use std::collections::BTreeMap;
use std::time::Instant;

use super::figures::scenario_figures;
use super::results::{ArmResult, Published, Report, publish, results};
use super::{Arm, Budget, Plan, Settings, prepare, run_scenarios, scenarios_of, with_experts};
use swarm_figures::charts::{BarGroup, BoxPanel, box_plots, grouped_bars};
use swarm_reconstruction::{Algo, Preset};

/// The learners and baselines in the order of the table and the figures.
const ORDER: [&str; 8] = [
    "expert",
    "ma-gail",
    "ma-gail-paper",
    "bc",
    "ps-airl",
    "random",
    "still",
    "avoiding",
];

/// The paper's learners.
fn arms(budget: &Budget) -> Vec<Arm> {
    vec![
        Arm::magail(budget),
        Arm::new(
            "ma-gail-paper",
            "MA-GAIL (paper settings)",
            Algo::MaGail,
            Preset::Paper,
            budget,
        ),
        Arm::bc(budget),
        Arm::ps_airl(budget),
    ]
}

fn short(label: &str) -> String {
    label.replace(" (paper settings)", "*")
}

/// The scenario panels of Figures 2 and 3.
#[derive(Default)]
struct Panels {
    /// Figure 2: returns from dataset starts.
    boxes: Vec<BoxPanel>,
    /// Figure 3b: normalised returns from dataset starts.
    bars_dataset: Vec<BarGroup>,
    /// Figure 3: normalised returns from random starts.
    bars_random: Vec<BarGroup>,
}

impl Panels {
    /// Adds one scenario's results.
    fn add(&mut self, name: &str, algorithms: &BTreeMap<String, ArmResult>) {
        self.boxes.push(BoxPanel {
            title: name.to_string(),
            boxes: ORDER
                .iter()
                .filter_map(|k| algorithms.get(*k))
                .map(|a| (short(&a.label), a.dataset.returns.clone()))
                .collect(),
        });
        let bars = |dataset: bool| BarGroup {
            name: name.to_string(),
            bars: ORDER
                .iter()
                .filter_map(|k| algorithms.get(*k))
                .map(|a| {
                    (
                        a.label.clone(),
                        a.init(dataset).normalized_mean.unwrap_or(f64::NAN),
                    )
                })
                .collect(),
        };
        self.bars_dataset.push(bars(true));
        self.bars_random.push(bars(false));
    }

    /// Draws Figures 2, 3 and 3b into `out`.
    fn draw(&self, out: &std::path::Path, budget: &Budget) -> anyhow::Result<()> {
        box_plots(
            &out.join("fig2_returns_dataset_starts.png"),
            &format!(
                "True episode returns from dataset starts ({} demonstrations, {} episodes x {} seeds; * paper settings)",
                budget.demos,
                budget.eval_episodes,
                budget.seeds.len()
            ),
            "true episode return",
            &self.boxes,
        )?;
        grouped_bars(
            &out.join("fig3_normalized_random_starts.png"),
            "Normalised return from random starts (random = 0, expert = 1)",
            "normalised return",
            &self.bars_random,
        )?;
        grouped_bars(
            &out.join("fig3b_normalized_dataset_starts.png"),
            "Normalised return from dataset starts (random = 0, expert = 1)",
            "normalised return",
            &self.bars_dataset,
        )
    }
}

/// `swarmtwin experiment paper`.
pub fn paper(args: &Settings) -> anyhow::Result<Published> {
    let start = Instant::now();
    let budget = Budget::of(args, 3);
    let chosen = with_experts(scenarios_of(args)?);
    let (scratch, models_root) = prepare(&args.out)?;
    let arms = arms(&budget);
    let plan = Plan {
        experiment: "paper",
        budget: &budget,
        arms: &arms,
        keep: Some("ma-gail"),
        pool_size: budget.demos,
        epsilons: &[0.0],
        scratch: &scratch,
        models_root: &models_root,
        // One learner at a time unless asked: the table's training times are
        // then of a learner alone on the machine.
        workers: args.jobs.unwrap_or(1),
    };
    let mut panels = Panels::default();
    let scenarios = run_scenarios(&plan, chosen, |bench, algorithms, learner| {
        if let Some(learner) = learner {
            scenario_figures(bench, learner, &args.out)?;
        }
        panels.add(&bench.scenario.name, algorithms);
        Ok(())
    })?;
    panels.draw(&args.out, &budget)?;
    let keys: Vec<String> = ORDER.iter().map(|k| (*k).to_string()).collect();
    publish(
        &args.out,
        &results("paper", budget, scenarios, start),
        &Report {
            title: "The paper's evaluation, reproduced",
            figures: "Figures: `fig1_traces_*.png` (Figure 1), `fig2_returns_dataset_starts.png` (Figure 2), `fig3_normalized_random_starts.png` and `fig3b_normalized_dataset_starts.png` (Figure 3), `fig4_coverage_*.png` (Figure 4).",
            keys: &keys,
            demonstrators: "the shipped experts",
        },
    )
}
