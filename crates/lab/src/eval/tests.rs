//! Evaluation of a user's own scenario, for which no expert is shipped: the
//! recorded swarm is the yardstick, scored on the very starts the model flew.

use std::path::{Path, PathBuf};

use swarm_learn::model::{ModelCard, scenario_fingerprint};
use swarm_sim::{Init, Scenario, run_episodes};

use super::*;

const EXPERT: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../models/experts/aggregation"
);

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swarm-lab-eval-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Aggregation under another name (so nothing shipped fits it), and the
/// shipped aggregation actor carded for it.
fn user_scenario(dir: &Path) -> (PathBuf, Scenario, PathBuf) {
    let text = swarm_sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "aggregation")
        .unwrap()
        .1
        .replace("name = \"aggregation\"", "name = \"my_swarm\"");
    let file = dir.join("my_swarm.toml");
    std::fs::write(&file, &text).unwrap();
    let scenario = Scenario::resolve(file.to_str().unwrap()).unwrap();
    assert_eq!(scenario.name, "my_swarm");
    let model = dir.join("model");
    std::fs::create_dir_all(&model).unwrap();
    let mut card: ModelCard = serde_json::from_str(
        &std::fs::read_to_string(Path::new(EXPERT).join("card.json")).unwrap(),
    )
    .unwrap();
    card.scenario = scenario.name.clone();
    card.scenario_fingerprint = scenario_fingerprint(&scenario);
    std::fs::write(
        model.join("card.json"),
        serde_json::to_string(&card).unwrap(),
    )
    .unwrap();
    std::fs::copy(Path::new(EXPERT).join("actor.bpk"), model.join("actor.bpk")).unwrap();
    (file, scenario, model)
}

fn settings(model: &Path, scenario: &Path, bag: Option<PathBuf>, init: InitFrom) -> Settings {
    Settings {
        source: PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into()),
        model: model.to_path_buf(),
        scenario: scenario.display().to_string(),
        episodes: 3,
        init,
        bag,
        seed: 7,
        expert: None,
    }
}

/// The bag holds the model's own episodes from seed 7; from those starts with
/// seed 7 the model flies them again, so it scores 1 against the observed
/// swarm, and the observed mean is the demonstrations' on the same starts.
#[test]
fn without_an_expert_the_recorded_swarm_is_the_yardstick() {
    let dir = scratch("observed");
    let (file, scenario, model_dir) = user_scenario(&dir);
    let model = load_model(&model_dir).unwrap();
    let flown = swarm_learn::eval::evaluate_model(&model, &scenario, 3, 7, &Init::Random).unwrap();
    let mut policy = NeuralPolicy::as_carded(&model);
    let eps = run_episodes(&scenario, &mut policy, 3, 7, &Init::Random, true).unwrap();
    assert_eq!(
        eps.iter().map(|e| e.episode_return).collect::<Vec<_>>(),
        flown.iter().map(|e| e.episode_return).collect::<Vec<_>>()
    );
    let bag = dir.join("bag");
    crate::bags_cmd::write_pool(&bag, &scenario, &eps, None, true).unwrap();

    let err = evaluate(&settings(&model_dir, &file, None, InitFrom::Random)).unwrap_err();
    let err = format!("{err:#}");
    assert!(
        err.contains("no shipped expert fits scenario")
            && err.contains("none is shipped for `my_swarm`")
            && err.contains("--bag BAG"),
        "{err}"
    );

    let r = evaluate(&settings(
        &model_dir,
        &file,
        Some(bag.clone()),
        InitFrom::Dataset,
    ))
    .unwrap();
    assert_eq!(r.yardstick, Yardstick::Observed);
    assert_eq!((r.expert.as_deref(), r.expert_mean_return), (None, None));
    assert_eq!(r.normalized_expert, None);
    assert_eq!(r.observed_same_starts, Some(true));
    let recorded = mean(
        &eps.iter()
            .map(|e| f64::from(e.episode_return))
            .collect::<Vec<_>>(),
    );
    let observed = r.observed_mean_return.unwrap();
    assert!(
        (observed - recorded).abs() < 1e-3,
        "{observed} vs {recorded}"
    );
    assert!((r.stats.mean_return - observed).abs() < 1e-3, "{r:?}");
    let n = r.normalized.unwrap();
    assert_eq!(r.normalized, r.normalized_observed);
    assert!((n - 1.0).abs() < 1e-3, "{n}");
    assert!(r.feature_distance.unwrap().expert.is_none());
    let table = text(&r);
    assert!(table.contains("yardstick: the recorded swarm"), "{table}");
    assert!(!table.contains("-0.000"), "{table}");
    assert!(
        table.contains("vs expert") && table.contains("vs observed"),
        "{table}"
    );

    let r = evaluate(&settings(&model_dir, &file, Some(bag), InitFrom::Random)).unwrap();
    assert_eq!(r.observed_same_starts, Some(false));
    assert!((r.observed_mean_return.unwrap() - recorded).abs() < 1e-3);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Where the shipped expert fits, it stays the yardstick and `normalized`
/// keeps its meaning; the observed swarm's scale is there beside it.
#[test]
fn a_fitting_expert_stays_the_yardstick() {
    let dir = scratch("expert");
    let scenario = Scenario::resolve("aggregation").unwrap();
    let eps = run_episodes(&scenario, &mut RandomPolicy, 2, 3, &Init::Random, true).unwrap();
    let bag = dir.join("bag");
    crate::bags_cmd::write_pool(&bag, &scenario, &eps, None, true).unwrap();
    let mut args = settings(
        Path::new(EXPERT),
        Path::new("aggregation"),
        Some(bag),
        InitFrom::Dataset,
    );
    args.episodes = 5;
    let r = evaluate(&args).unwrap();
    assert_eq!(r.yardstick, Yardstick::Expert);
    assert_eq!(r.expert.as_deref(), Some("models/experts/aggregation"));
    assert_eq!(r.normalized, r.normalized_expert);
    assert!(
        (r.normalized.unwrap() - 1.0).abs() < 1e-9,
        "the expert against itself"
    );
    // Five episodes from two starts: demonstrations 0, 1, 0, 1, 0.
    let demo: Vec<f64> = eps.iter().map(|e| f64::from(e.episode_return)).collect();
    let on_starts = (3.0 * demo[0] + 2.0 * demo[1]) / 5.0;
    let observed = r.observed_mean_return.unwrap();
    assert!(
        (observed - on_starts).abs() < 1e-3,
        "{observed} vs {on_starts}"
    );
    assert!(r.normalized_observed.is_some());
    let _ = std::fs::remove_dir_all(&dir);
}
