//! What replay publishes besides the goals: `/compare/metrics` (a
//! DiagnosticArray of the step's [`StepMetrics`]) and `/viz/markers` (the scene
//! for RViz or Foxglove: arena, entities, both swarms and their trails).

use nalgebra::Vector3;
use swarm_msgs::builtin_interfaces::Time;
use swarm_msgs::diagnostic_msgs::{DiagnosticArray, DiagnosticStatus, KeyValue};
use swarm_msgs::geometry_msgs::{Point, Pose, Vector3 as MsgVector3};
use swarm_msgs::std_msgs::{ColorRGBA, Header};
use swarm_msgs::topics::WORLD_FRAME;
use swarm_msgs::visualization_msgs::{Marker, MarkerArray};
use swarm_ros as ros;
use swarm_sim::{Cell, MotionWorld, Scenario};

use crate::metrics::StepMetrics;

/// A header in the `world` frame, stamped now.
fn stamp_now() -> Header {
    Header {
        stamp: Time::from_nanos(ros::now_ns()),
        frame_id: WORLD_FRAME.into(),
    }
}

/// `/compare/metrics`: the comparison at one step, and the off-plan steps so far.
pub(crate) fn metrics_message(m: &StepMetrics, off_plan: usize) -> DiagnosticArray {
    let kv = |key: &str, value: String| KeyValue {
        key: key.into(),
        value,
    };
    DiagnosticArray {
        header: stamp_now(),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::OK,
            name: "swarmtwin/compare".into(),
            message: format!("episode {} step {}", m.episode, m.step),
            hardware_id: "twin".into(),
            values: vec![
                kv("episode", m.episode.to_string()),
                kv("step", m.step.to_string()),
                kv("twin_return", format!("{:.4}", m.twin_return)),
                kv("observed_return", format!("{:.4}", m.observed_return)),
                kv(
                    "feature_distance",
                    m.feature_distance
                        .map_or("nan".into(), |d| format!("{d:.5}")),
                ),
                kv("coverage_overlap", format!("{:.4}", m.coverage_overlap)),
                kv("off_plan_steps", off_plan.to_string()),
            ],
        }],
    }
}

fn colour(r: f32, g: f32, b: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a: 1.0 }
}

fn point(x: f64, y: f64, z: f64) -> Point {
    Point { x, y, z }
}

fn marker(ns: &str, id: i32, kind: i32, scale: f64, c: ColorRGBA, points: Vec<Point>) -> Marker {
    Marker {
        header: stamp_now(),
        ns: ns.into(),
        id,
        marker_type: kind,
        action: Marker::ADD,
        pose: Pose::default(),
        scale: MsgVector3 {
            x: scale,
            y: scale,
            z: scale,
        },
        color: c,
        points,
        ..Marker::default()
    }
}

/// The scene for RViz or Foxglove: arena, entities, both swarms and their trails.
pub(crate) fn markers_message(
    scenario: &Scenario,
    world: &MotionWorld,
    twin: &[Vec<Vector3<f64>>],
    observed: &[Vec<Vector3<f64>>],
) -> MarkerArray {
    let [x0, x1, y0, y1] = scenario.motion.arena_bounds();
    let mut markers = vec![marker(
        "arena",
        0,
        Marker::LINE_STRIP,
        0.02,
        colour(0.3, 0.3, 0.3),
        vec![
            point(x0, y0, 0.0),
            point(x1, y0, 0.0),
            point(x1, y1, 0.0),
            point(x0, y1, 0.0),
            point(0.0, 0.0, 0.0),
        ],
    )];
    let entities = scenario
        .entities
        .cells
        .iter()
        .map(|c| {
            let (x, y) = world.map().centre(Cell::new(c[0] as i16, c[1] as i16));
            point(x, y, scenario.motion.hover_height_m)
        })
        .collect();
    markers.push(marker(
        "entities",
        0,
        Marker::CUBE_LIST,
        0.15,
        colour(0.2, 0.2, 0.2),
        entities,
    ));
    for (name, tracks, c) in [
        ("twin", twin, colour(0.12, 0.47, 0.71)),
        ("observed", observed, colour(1.0, 0.5, 0.05)),
    ] {
        let now: Vec<Point> = tracks
            .iter()
            .filter_map(|t| t.last())
            .map(|p| point(p.x, p.y, p.z))
            .collect();
        markers.push(marker(name, 0, Marker::SPHERE_LIST, 0.12, c, now));
        for (i, t) in tracks.iter().enumerate() {
            let trail = t.iter().map(|p| point(p.x, p.y, p.z)).collect();
            markers.push(marker(
                &format!("{name}_trails"),
                i as i32,
                Marker::LINE_STRIP,
                0.015,
                c,
                trail,
            ));
        }
    }
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_metrics_message_carries_every_value_formatted() {
        let m = StepMetrics {
            episode: 2,
            step: 9,
            twin_return: -1.23456,
            observed_return: 0.5,
            feature_distance: None,
            coverage_overlap: 0.75,
        };
        let msg = metrics_message(&m, 3);
        let status = &msg.status[0];
        assert_eq!(status.message, "episode 2 step 9");
        let values: Vec<(&str, &str)> = status
            .values
            .iter()
            .map(|kv| (kv.key.as_str(), kv.value.as_str()))
            .collect();
        assert_eq!(
            values,
            [
                ("episode", "2"),
                ("step", "9"),
                ("twin_return", "-1.2346"),
                ("observed_return", "0.5000"),
                ("feature_distance", "nan"),
                ("coverage_overlap", "0.7500"),
                ("off_plan_steps", "3"),
            ]
        );
    }

    #[test]
    fn the_scene_has_the_arena_entities_and_both_swarms_with_their_trails() {
        let scenario = Scenario::resolve("aggregation").unwrap();
        let world = MotionWorld::new(&scenario);
        let trail = vec![Vector3::new(1.0, 1.0, 0.5), Vector3::new(1.5, 1.0, 0.5)];
        let twin = vec![trail.clone(); 3];
        let observed = vec![trail; 3];
        let scene = markers_message(&scenario, &world, &twin, &observed);
        // Arena, entities, then per swarm its drones and one trail per drone.
        assert_eq!(scene.markers.len(), 2 + 2 * (1 + 3));
        assert_eq!(scene.markers[0].ns, "arena");
        assert_eq!(scene.markers[2].ns, "twin");
        assert_eq!(scene.markers[2].points.len(), 3);
        assert_eq!(scene.markers[3].ns, "twin_trails");
        assert_eq!(scene.markers[3].points.len(), 2);
        assert_eq!(scene.markers[6].ns, "observed");
    }
}
