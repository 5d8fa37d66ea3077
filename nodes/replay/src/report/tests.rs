//! Unit tests of the report: its JSON both ways, the summary text, and
//! [`summarise`] on tracks flown without DDS.

use super::*;

fn report(against: Against, goals: GoalMode) -> ReplayReport {
    ReplayReport {
        scenario: "aggregation".into(),
        model: "model".into(),
        against,
        episodes: 1,
        twin_mean_return: -3.5,
        observed_mean_return: -2.25,
        random_mean_return: -10.0,
        expert_mean_return: None,
        normalization: Yardstick::Observed,
        twin_normalized: Some(0.65),
        observed_normalized: None,
        return_ratio: None,
        twin_normalized_expert: None,
        twin_normalized_observed: Some(0.65),
        feature_distance_twin: Some(0.125),
        feature_distance_random: None,
        coverage_overlap_twin: 0.5,
        coverage_overlap_random: 0.25,
        goals,
        goals_published: 12,
        unsent_messages: 0,
        ticks: 0,
        tick_p50_ms: f64::NAN,
        tick_p99_ms: f64::NAN,
        interrupted: true,
        report_dir: "out".into(),
        per_episode: vec![EpisodeReport {
            bag_episode: Some(0),
            start: vec![[1, 2], [3, 4]],
            start_matched: true,
            twin_return: -3.5,
            observed_return: -2.25,
            off_plan_steps: 2,
        }],
        metrics: vec![StepMetrics {
            episode: 0,
            step: 1,
            twin_return: -0.5,
            observed_return: -0.25,
            feature_distance: None,
            coverage_overlap: 1.0,
        }],
        still_normalized: Some(0.1),
        avoiding_normalized: None,
        behaviour: None,
        metres: None,
    }
}

/// The JSON reads back into the same report (NaN tick times, written as
/// `null`, included), with the names the command line uses.
#[test]
fn the_json_reads_back_into_the_same_report() {
    for (against, goals, spelled) in [
        (Against::Bag, GoalMode::PerDrone, r#""against":"bag""#),
        (Against::Live, GoalMode::Swarm, r#""against":"live""#),
    ] {
        let json = serde_json::to_string(&report(against, goals)).unwrap();
        assert!(json.contains(spelled), "{json}");
        assert!(
            json.contains(&format!(r#""goals":"{}""#, goals.name())),
            "{json}"
        );
        assert!(json.contains(r#""tick_p50_ms":null"#), "{json}");
        let back: ReplayReport = serde_json::from_str(&json).unwrap();
        assert!(back.tick_p50_ms.is_nan() && back.tick_p99_ms.is_nan());
        assert_eq!((back.against, back.goals), (against, goals));
        assert_eq!(serde_json::to_string(&back).unwrap(), json);
    }
    let mut timed = report(Against::Bag, GoalMode::PerDrone);
    (timed.tick_p50_ms, timed.tick_p99_ms) = (0.1 + 0.2, 1.0 / 3.0);
    let back: ReplayReport = serde_json::from_str(&serde_json::to_string(&timed).unwrap()).unwrap();
    assert_eq!(
        (back.tick_p50_ms, back.tick_p99_ms),
        (timed.tick_p50_ms, timed.tick_p99_ms)
    );
}

/// A report written before the yardstick was recorded still reads: the expert
/// scale, and no figures on the other.
#[test]
fn a_report_without_the_yardstick_fields_reads_as_the_experts() {
    let mut json: serde_json::Value =
        serde_json::to_value(report(Against::Bag, GoalMode::PerDrone)).unwrap();
    assert_eq!(json["normalization"], "observed");
    let fields = json.as_object_mut().unwrap();
    for key in [
        "normalization",
        "twin_normalized_expert",
        "twin_normalized_observed",
    ] {
        assert!(fields.remove(key).is_some(), "{key}");
    }
    let back: ReplayReport = serde_json::from_value(json).unwrap();
    assert_eq!(back.normalization, Yardstick::Expert);
    assert_eq!(back.twin_normalized_observed, None);
}

#[test]
fn the_summary_names_what_was_flown_and_marks_what_is_missing() {
    let text = summary_text(&report(Against::Live, GoalMode::Swarm));
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines[0],
        "replayed 1 episode(s) of aggregation on the twin against the live (interrupted)"
    );
    assert_eq!(
        lines[1],
        "  normalised return: random swarm 0, observed swarm 1 (no shipped expert fits aggregation)"
    );
    assert_eq!(
        lines[3],
        format!(
            "  {:<28} {:>10} {:>10}",
            "normalised return", "0.650", "0.000"
        )
    );
    assert_eq!(
        lines[4],
        format!(
            "  {:<28} {:>10} {:>10}",
            "  against the expert", "n/a", "n/a"
        )
    );
    assert_eq!(
        lines[5],
        format!(
            "  {:<28} {:>10} {:>10}",
            "feature distance to observed", "0.125", "n/a"
        )
    );
    assert_eq!(
        lines[7],
        "  observed swarm: normalised return n/a; twin / observed n/a"
    );
    assert_eq!(
        lines[8],
        "  baselines no one would call a twin: standing still 0.100 (behaviour n/a), random avoiding the fixed entities n/a (behaviour n/a)"
    );
    assert_eq!(
        lines[9],
        "  control tick (twin's cells in, goals out, swarm): p50 NaN ms, p99 NaN ms over 0 ticks"
    );
    assert_eq!(lines[10], "  report: out");
    assert_eq!(lines.len(), 11);
    let mut with_expert = report(Against::Bag, GoalMode::PerDrone);
    with_expert.normalization = Yardstick::Expert;
    let text = summary_text(&with_expert);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[1].contains("shipped expert 1"), "{text}");
    assert_eq!(
        lines[4],
        format!(
            "  {:<28} {:>10} {:>10}",
            "  against the observed swarm", "0.650", "0.000"
        )
    );
}

fn settings() -> Settings {
    Settings {
        source: swarm_ingest::PoseSource::PoseTopics(swarm_msgs::topics::POSE_PATTERN.into()),
        model: "model".into(),
        model_topic: None,
        bag: None,
        live: false,
        scenario: None,
        namespace: String::new(),
        episodes: 2,
        time_scale: 1.0,
        out: "out".into(),
        seed: 4,
        goals: GoalMode::PerDrone,
    }
}

/// What a twin flew when it flew exactly the observed tracks: two random
/// episodes of `scenario`.
fn flown_as_observed(scenario: &Scenario) -> Flown {
    let tracks: Vec<Track> = run_episodes(scenario, &mut RandomPolicy, 2, 9, &Init::Random, true)
        .unwrap()
        .into_iter()
        .filter_map(|e| e.cells)
        .collect();
    let per_episode = tracks
        .iter()
        .map(|t| {
            let r = swarm_sim::tracks::track_return(scenario, t).unwrap();
            EpisodeReport {
                bag_episode: None,
                start: t[0].iter().map(|c| [c.x, c.y]).collect(),
                start_matched: true,
                twin_return: r,
                observed_return: r,
                off_plan_steps: 0,
            }
        })
        .collect();
    Flown {
        observed: tracks.clone(),
        twin: tracks,
        per_episode,
        ticks_ms: vec![3.0, 1.0, 2.0],
        published: 30,
        ..Flown::default()
    }
}

/// A twin that flew exactly what was observed: full overlap, the same
/// normalised return, a ratio of 1; the tick times' percentiles.
#[test]
fn a_twin_flying_the_observed_tracks_matches_them() {
    let scenario = Scenario::resolve("aggregation").unwrap();
    let flown = flown_as_observed(&scenario);
    let r = summarise(&settings(), &scenario, &flown, false).unwrap();
    assert_eq!(r.normalization, Yardstick::Expert);
    assert_eq!(r.twin_normalized_expert, r.twin_normalized);
    assert_eq!(r.against, Against::Bag);
    assert_eq!(r.episodes, 2);
    assert_eq!(r.twin_mean_return, r.observed_mean_return);
    assert!(r.expert_mean_return.is_some());
    assert_eq!(r.twin_normalized, r.observed_normalized);
    assert!((r.coverage_overlap_twin - 1.0).abs() < 1e-12);
    assert!(r.feature_distance_twin.is_some() && r.feature_distance_random.is_some());
    assert_eq!((r.ticks, r.tick_p50_ms, r.goals_published), (3, 2.0, 30));
    if let Some(ratio) = r.return_ratio {
        assert!((ratio - 1.0).abs() < 1e-12);
    }
    assert!(summarise(&settings(), &scenario, &Flown::default(), true).is_err());
}

/// A scenario no shipped expert fits (another name, or the shipped name on
/// another grid) is measured against the observed swarm: it is 1, the twin
/// that flew its tracks is 1, and the ratio is defined.
#[test]
fn without_a_fitting_expert_the_observed_swarm_is_the_yardstick() {
    let aggregation = Scenario::resolve("aggregation").unwrap();
    let mut renamed = aggregation.clone();
    renamed.name = "my_swarm".into();
    let text = swarm_sim::scenario::BUILTIN
        .iter()
        .find(|(n, _)| *n == "aggregation")
        .unwrap()
        .1
        .replace("width = 10", "width = 12");
    let wider = Scenario::from_toml(&text, "aggregation_wide.toml").unwrap();
    assert_eq!(wider.name, "aggregation");
    for scenario in [renamed, wider] {
        let r = summarise(&settings(), &scenario, &flown_as_observed(&scenario), false).unwrap();
        assert_eq!(r.normalization, Yardstick::Observed, "{}", scenario.name);
        assert_eq!(r.expert_mean_return, None);
        assert_eq!(r.twin_normalized_expert, None);
        assert_eq!(r.observed_normalized, Some(1.0));
        let twin = r.twin_normalized.unwrap();
        assert!((twin - 1.0).abs() < 1e-12, "{twin}");
        assert_eq!(r.twin_normalized, r.twin_normalized_observed);
        assert!((r.return_ratio.unwrap() - 1.0).abs() < 1e-12);
        assert!(summary_text(&r).contains("observed swarm 1"));
    }
}

/// Against the observed swarm the twin's score is how far it gets from the
/// random swarm towards the observed one: half way is 0.5, whatever the expert.
#[test]
fn the_observed_scale_runs_from_random_to_observed() {
    let scenario = Scenario::resolve("homing").unwrap();
    let mut flown = flown_as_observed(&scenario);
    let r = summarise(&settings(), &scenario, &flown, false).unwrap();
    let (random, observed) = (r.random_mean_return, r.observed_mean_return);
    assert!(observed != random);
    let half = random + 0.5 * (observed - random);
    for e in &mut flown.per_episode {
        e.twin_return = half;
    }
    let r = summarise(&settings(), &scenario, &flown, false).unwrap();
    assert_eq!(r.normalization, Yardstick::Expert);
    let scaled = r.twin_normalized_observed.unwrap();
    assert!((scaled - 0.5).abs() < 1e-9, "{scaled}");
    assert!((r.return_ratio.unwrap() - 0.5).abs() < 1e-9);
}
