//! `swarmtwin experiment sweep`: MA-GAIL against the number of demonstrations,
//! against the expert's action noise, and with each of its ideas taken away.

use std::collections::BTreeMap;
use std::time::Instant;

use swarm_learn::magail::DiscInputs;

use super::results::{ArmResult, Published, Report, publish, results};
use super::{Arm, Budget, Plan, Settings, prepare, run_scenarios, scenarios_of, with_experts};
use swarm_figures::charts::{BarGroup, grouped_bars};
use swarm_figures::plot::{Series, line_chart};
use swarm_reconstruction::{Algo, Preset};

/// The expert noise levels of the pools (the first is the clean expert).
const EPSILONS: [f32; 3] = [0.0, 0.25, 0.5];

/// The sweep's learners: `(all, ablations)`, the ablations the last of all.
fn arms(budget: &Budget, counts: &[usize]) -> (Vec<Arm>, Vec<Arm>) {
    let base =
        |key: &str, label: &str| Arm::new(key, label, Algo::MaGail, Preset::Swarmtwin, budget);
    let mut arms: Vec<Arm> = counts
        .iter()
        .map(|&n| Arm {
            demos: n,
            ..base(&format!("demos-{n}"), &format!("MA-GAIL-{n}"))
        })
        .collect();
    for &e in &EPSILONS[1..] {
        arms.push(Arm {
            epsilon: e,
            ..base(&format!("epsilon-{e}"), &format!("epsilon {e}"))
        });
    }
    let ablations: Vec<Arm> = vec![
        base("no-sharing", "no demonstration sharing").with(|c| c.share_demonstrations = false),
        base("shared-discriminator", "one shared discriminator")
            .with(|c| c.shared_discriminator = true),
        base("raw-observations", "raw observations").with(|c| c.inputs = DiscInputs::Observations),
        base("single-step", "single-step features").with(|c| c.transitions = false),
        base("forgetful", "no learner memory").with(|c| c.learner_buffer = 0),
        base("no-warm-start", "no BC warm start").with(|c| c.warm_start_epochs = 0),
        base("final-policy", "final policy, no selection").with(|c| c.select_every = 0),
        Arm::new(
            "paper-preset",
            "paper settings",
            Algo::MaGail,
            Preset::Paper,
            budget,
        ),
    ];
    arms.extend(ablations.clone());
    (arms, ablations)
}

/// The sweep's figures, filled one scenario at a time.
struct Panels<'a> {
    /// The demonstration counts swept.
    counts: &'a [usize],
    /// The ablations, for their bars.
    ablations: &'a [Arm],
    /// The key of the full learner at the default budget.
    reference_key: String,
    /// Normalised return against demonstrations, per scenario and init.
    demo_series: Vec<(String, Vec<(f64, f64)>)>,
    /// Normalised return against expert noise.
    noise_bars: Vec<BarGroup>,
    /// Normalised return of each ablation.
    ablation_bars: Vec<BarGroup>,
}

impl Panels<'_> {
    /// Adds one scenario's results.
    fn add(&mut self, name: &str, algorithms: &BTreeMap<String, ArmResult>) {
        let norm = |key: &str, dataset: bool| {
            algorithms
                .get(key)
                .and_then(|a| a.init(dataset).normalized_mean)
                .unwrap_or(f64::NAN)
        };
        for dataset in [true, false] {
            self.demo_series.push((
                format!(
                    "{}, {} starts",
                    name,
                    if dataset { "dataset" } else { "random" }
                ),
                self.counts
                    .iter()
                    .map(|&n| (n as f64, norm(&format!("demos-{n}"), dataset)))
                    .collect::<Vec<_>>(),
            ));
        }
        let mut noise = vec![("epsilon 0".to_string(), norm(&self.reference_key, true))];
        noise.extend(
            EPSILONS[1..]
                .iter()
                .map(|e| (format!("epsilon {e}"), norm(&format!("epsilon-{e}"), true))),
        );
        self.noise_bars.push(BarGroup {
            name: name.to_string(),
            bars: noise,
        });
        let mut abl = vec![(
            "MA-GAIL (all of it)".to_string(),
            norm(&self.reference_key, true),
        )];
        abl.extend(
            self.ablations
                .iter()
                .map(|a| (a.label.clone(), norm(&a.key, true))),
        );
        self.ablation_bars.push(BarGroup {
            name: name.to_string(),
            bars: abl,
        });
    }

    /// Draws the three sweep figures into `out`.
    fn draw(&self, out: &std::path::Path) -> anyhow::Result<()> {
        let series: Vec<Series> = self
            .demo_series
            .iter()
            .map(|(label, points)| Series {
                label,
                points: points.clone(),
            })
            .collect();
        line_chart(
            &out.join("sweep_demonstrations.png"),
            "MA-GAIL: normalised return against demonstrations",
            "demonstrations",
            "normalised return",
            &series,
        )?;
        grouped_bars(
            &out.join("sweep_noise.png"),
            "MA-GAIL from noisy experts (dataset starts; normalised against the clean expert)",
            "normalised return",
            &self.noise_bars,
        )?;
        grouped_bars(
            &out.join("sweep_ablations.png"),
            "What each idea buys (dataset starts)",
            "normalised return",
            &self.ablation_bars,
        )
    }
}

/// `swarmtwin experiment sweep`.
pub fn sweep(args: &Settings) -> anyhow::Result<Published> {
    let start = Instant::now();
    let budget = Budget::of(args, 1);
    let chosen = with_experts(scenarios_of(args)?);
    let (scratch, models_root) = prepare(&args.out)?;
    let counts: Vec<usize> = if budget.quick {
        vec![50, 100]
    } else {
        vec![200, 300, 400, 500]
    };
    let (arms, ablations) = arms(&budget, &counts);
    let plan = Plan {
        experiment: "sweep",
        budget: &budget,
        arms: &arms,
        keep: None,
        pool_size: counts.iter().copied().max().unwrap_or(budget.demos),
        epsilons: &EPSILONS,
        scratch: &scratch,
        models_root: &models_root,
        // Each learner trains as its seed alone fixes, so only its training
        // times depend on this.
        workers: args.jobs.unwrap_or_else(super::default_jobs),
    };
    let mut panels = Panels {
        counts: &counts,
        ablations: &ablations,
        reference_key: format!("demos-{}", budget.demos),
        demo_series: Vec::new(),
        noise_bars: Vec::new(),
        ablation_bars: Vec::new(),
    };
    let scenarios = run_scenarios(&plan, chosen, |bench, algorithms, _| {
        panels.add(&bench.scenario.name, algorithms);
        Ok(())
    })?;
    panels.draw(&args.out)?;
    let mut keys = vec!["expert".to_string(), "random".to_string()];
    keys.extend(arms.iter().map(|a| a.key.clone()));
    keys.extend(["still".to_string(), "avoiding".to_string()]);
    publish(
        &args.out,
        &results("sweep", budget, scenarios, start),
        &Report {
            title: "Demonstrations, expert noise and ablations",
            figures: "Figures: `sweep_demonstrations.png`, `sweep_noise.png`, `sweep_ablations.png`. Noisy pools replace each expert action by a random one with probability epsilon; learners are normalised against the clean expert.",
            keys: &keys,
            demonstrators: "the shipped experts",
        },
    )
}
