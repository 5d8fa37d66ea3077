//! Unit tests of scenario loading: the built-ins and errors that name the file and the field.

use super::*;

#[test]
fn builtins_load_with_the_paper_sizes() {
    let all = Scenario::builtins().unwrap();
    let dims: Vec<_> = all.iter().map(|s| (s.name.as_str(), s.obs_dim())).collect();
    assert_eq!(
        dims,
        [
            ("aggregation", 10),
            ("homing", 12),
            ("obstacle_avoidance", 12)
        ]
    );
    for s in &all {
        assert_eq!((s.grid.width, s.grid.height, s.n_agents()), (10, 10, 3));
        assert_eq!(s.episode.steps, 50);
        assert_eq!(s.agents.perception_range, 6);
    }
}

#[test]
fn unknown_name_lists_the_choices() {
    let err = Scenario::resolve("flocking").unwrap_err().to_string();
    assert!(err.contains("unknown scenario `flocking`"), "{err}");
    assert!(err.contains("obstacle_avoidance"), "{err}");
}

fn with(edit: impl Fn(&str) -> String) -> String {
    let base = BUILTIN[0].1;
    Scenario::from_toml(&edit(base), "bad.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn off_grid_entity_is_named() {
    let err = with(|s| s.replace("[2, 7]", "[12, 7]"));
    assert!(
        err.starts_with("bad.toml: field `entities.cells[0]`"),
        "{err}"
    );
    assert!(err.contains("off the 10 x 10 grid"), "{err}");
}

#[test]
fn unknown_field_is_named() {
    let err = with(|s| s.replace("steps = 50", "steps = 50\nlength = 3"));
    assert!(err.starts_with("bad.toml:"), "{err}");
    assert!(err.contains("length"), "{err}");
}

#[test]
fn wrong_type_is_named() {
    let err = with(|s| s.replace("count = 3", "count = \"three\""));
    assert!(err.contains("bad.toml"), "{err}");
    assert!(err.contains("invalid type"), "{err}");
}

#[test]
fn negative_threshold_is_refused() {
    let err = with(|s| s.replace("threshold = 1.5", "threshold = -1.0"));
    assert!(err.contains("field `reward.threshold`"), "{err}");
}

#[test]
fn too_many_agents_is_refused() {
    let err = with(|s| s.replace("count = 3", "count = 99"));
    assert!(err.contains("do not fit"), "{err}");
}

#[test]
fn missing_file_is_named() {
    let err = Scenario::resolve("/nonexistent/x.toml")
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/x.toml"), "{err}");
}

#[test]
fn timing_is_auto_unless_pinned() {
    for s in Scenario::builtins().unwrap() {
        assert_eq!(s.episode.timing, Timing::Auto, "{}", s.name);
    }
    let base = BUILTIN[0].1;
    let pinned = base.replace("steps = 50", "steps = 50\ntiming = \"pinned\"");
    let s = Scenario::from_toml(&pinned, "pinned.toml").unwrap();
    assert_eq!(s.episode.timing, Timing::Pinned);
    let auto = base.replace("steps = 50", "steps = 50\ntiming = \"auto\"");
    let s = Scenario::from_toml(&auto, "auto.toml").unwrap();
    assert_eq!(s.episode.timing, Timing::Auto);
}

#[test]
fn unknown_timing_is_named() {
    let err = with(|s| s.replace("steps = 50", "steps = 50\ntiming = \"inferred\""));
    assert!(err.starts_with("bad.toml:"), "{err}");
    assert!(err.contains("auto") && err.contains("pinned"), "{err}");
}

#[test]
fn memory_cues_are_read_in_order_and_listed_once() {
    let base = BUILTIN[0].1;
    let plain = Scenario::from_toml(base, "plain.toml").unwrap();
    assert!(plain.agents.memory.is_empty());
    let text = base.replace(
        "perception_range",
        "memory = [\"time\", \"visited\"]\nperception_range",
    );
    let s = Scenario::from_toml(&text, "memory.toml").unwrap();
    assert_eq!(s.agents.memory, [MemoryCue::Time, MemoryCue::Visited]);
    assert_eq!(s.obs_dim(), plain.obs_dim() + 5);
    assert_eq!(s.entity_obs_dim(), plain.obs_dim());
    let err = with(|s| {
        s.replace(
            "perception_range",
            "memory = [\"time\", \"time\"]\nperception_range",
        )
    });
    assert!(err.contains("field `agents.memory`"), "{err}");
    assert!(err.contains("`time` is listed twice"), "{err}");
    let err = with(|s| {
        s.replace(
            "perception_range",
            "memory = [\"heading\"]\nperception_range",
        )
    });
    assert!(err.contains("bad.toml") && err.contains("visited"), "{err}");
}
