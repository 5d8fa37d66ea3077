//! The fly loop: waits for the twin, then flies each episode: the twin to the
//! start cells first, then one control tick per control period (the twin's
//! cells in, the planner's goals out), recording both swarms' tracks and
//! publishing the comparison after each tick.

use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use anyhow::Context as _;
use nalgebra::Vector3;
use swarm_learn::model::PolicyModel;
use swarm_msgs::topics::{MARKERS_TOPIC, METRICS_TOPIC};
use swarm_ros as ros;
use swarm_sim::metric::Point;
use swarm_sim::tracks::{Track, track_return};
use swarm_sim::{Cell, GridMap, MotionWorld, Scenario};

use crate::Settings;
use crate::link::{Link, cells_of};
use crate::messages::{markers_message, metrics_message};
use crate::metrics::{RunningComparison, StepMetrics};
use crate::plan::{Planner, distinct_cells, next_goals};
use crate::report::{EpisodeReport, Flown};

/// What replay compares the twin with, per episode.
pub(crate) struct Target {
    bag_episode: Option<u32>,
    /// The recorded cells (`--bag`), or just the start (`--live`).
    cells: Track,
    /// For a swarm that does not hover (`timing = "sampled"`): the recorded
    /// poses the cells were walked from, `[step][agent]`; empty else.
    positions_m: Vec<Vec<Point>>,
}

/// The recorded episodes to fly against (`--bag`; none for `--live`).
pub(crate) fn targets(args: &Settings, scenario: &Scenario) -> anyhow::Result<Vec<Target>> {
    let Some(bag) = &args.bag else {
        return Ok(Vec::new());
    };
    let recorded =
        swarm_ingest::load_recordings(std::slice::from_ref(bag), scenario, &args.source)?;
    let mut positions = recorded.positions_m.into_iter();
    Ok(recorded
        .tracks
        .into_iter()
        .take(args.episodes as usize)
        .enumerate()
        .map(|(k, cells)| Target {
            bag_episode: Some(k as u32),
            cells,
            positions_m: positions.next().unwrap_or_default(),
        })
        .collect())
}

/// What every episode of one replay shares.
struct Flight<'a> {
    args: &'a Settings,
    scenario: &'a Scenario,
    world: MotionWorld,
    map: GridMap,
    ns: &'a str,
    /// Wall time of one control period at the twin's time scale.
    period: Duration,
}

/// Flies every episode on the twin, from `targets`' starts (`--bag`) or the
/// live swarm's cells (`--live`).
pub(crate) async fn fly(
    args: &Settings,
    scenario: &Scenario,
    model: &PolicyModel,
    ns: &str,
    targets: Vec<Target>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<Flown> {
    let context = ros::context()?;
    let mut node = ros::node(&context, swarm_msgs::topics::REPLAY_NODE)?;
    let n = scenario.n_agents();
    let mut link = Link::open(&mut node, ns, n, (args.goals, args.live), stop)?;
    let world = MotionWorld::new(scenario);
    let flight = Flight {
        args,
        scenario,
        map: *world.map(),
        world,
        ns,
        period: Duration::from_secs_f64(scenario.motion.control_period_s / args.time_scale),
    };
    flight.wait_for_poses(&mut link).await?;
    let episodes = if args.live {
        args.episodes as usize
    } else {
        targets.len()
    };
    let mut comparison = RunningComparison::new(scenario);
    let mut flown = Flown::default();
    for k in 0..episodes {
        if link.stopped() {
            break;
        }
        let (bag_episode, recorded, recorded_m) = match targets.get(k) {
            Some(t) => (t.bag_episode, Some(t.cells.clone()), t.positions_m.clone()),
            None => (None, None, Vec::new()),
        };
        let start = match &recorded {
            Some(cells) => cells.first().cloned().context("an empty demonstration")?,
            None => cells_of(&flight.map, &link.live_at)
                .context("the live swarm's poses left the arena")?,
        };
        let limit = flight.fly_to_start(&mut link, &start).await;
        let twin_start = flight.twin_start(&link, k, &start, limit)?;
        let mut episode = Episode::begin(
            &flight,
            model,
            &mut link,
            k,
            (bag_episode, recorded, start),
            twin_start,
        )?;
        episode.recorded_m = recorded_m;
        episode
            .fly(&flight, &mut link, &mut comparison, &mut flown)
            .await?;
        episode.finish(&flight, episodes, &mut flown)?;
    }
    // Leave the twin hovering where it is: stop sending and let its watchdog hold.
    flown.published = link.published;
    Ok(flown)
}

impl Flight<'_> {
    /// Waits until the twin (and the live swarm) answer for every drone, or
    /// says which is missing.
    async fn wait_for_poses(&self, link: &mut Link) -> anyhow::Result<()> {
        let (map, ns, scenario) = (&self.map, self.ns, self.scenario);
        let n = scenario.n_agents();
        let waited = Instant::now();
        while cells_of(map, &link.twin_at).is_none()
            || (self.args.live && cells_of(map, &link.live_at).is_none())
        {
            if link.stopped() {
                anyhow::bail!("interrupted before the twin answered");
            }
            let heard = link.twin_at.iter().filter(|p| p.is_some()).count();
            if heard > 0 && heard < n && waited.elapsed() > Duration::from_secs(5) {
                anyhow::bail!(
                    "the twin on {ns}/cf*/pose answers for {heard} of {n} drones after 5 s: is it flying --scenario {}? (the model flies {n}); nothing was flown",
                    scenario.name
                );
            }
            if waited.elapsed() > Duration::from_secs(30) {
                let missing = if cells_of(map, &link.twin_at).is_none() {
                    format!(
                        "the twin on {}/cf*/pose (is `swarmtwin twin --namespace {}` running on this ROS_DOMAIN_ID?)",
                        ns,
                        if ns.is_empty() { "/" } else { ns }
                    )
                } else {
                    "the live swarm on /cf*/pose".to_string()
                };
                anyhow::bail!("no poses from {missing} after 30 s; nothing was flown");
            }
            link.wait(Duration::from_millis(100)).await;
        }
        Ok(())
    }

    /// Flies the twin to `start` until every drone is there, the time allowed
    /// (returned) has passed, or replay is stopped.
    async fn fly_to_start(&self, link: &mut Link, start: &[Cell]) -> Duration {
        let goals: Vec<Vector3<f64>> = start.iter().map(|&c| self.world.goal_position(c)).collect();
        link.send_goals(&goals);
        let limit = Duration::from_secs_f64((90.0 / self.args.time_scale).max(5.0));
        let began = Instant::now();
        loop {
            link.wait(Duration::from_millis(20)).await;
            let there = link.twin_at.iter().zip(&goals).all(|(p, g)| {
                p.is_some_and(|p| (p.x - g.x).hypot(p.y - g.y) < 0.03 && (p.z - g.z).abs() < 0.05)
            });
            if there || began.elapsed() > limit || link.stopped() {
                break;
            }
        }
        limit
    }

    /// The cells the twin's plan starts from in episode `k` (a cell of its own
    /// for every drone), warning where drones share one or the twin fell short
    /// of `start` in `limit`.
    fn twin_start(
        &self,
        link: &Link,
        k: usize,
        start: &[Cell],
        limit: Duration,
    ) -> anyhow::Result<Vec<Cell>> {
        let stands =
            cells_of(&self.map, &link.twin_at).context("the twin's poses left the arena")?;
        let twin_start = distinct_cells(&self.map, &stands);
        if twin_start != stands {
            let moved: Vec<String> = (0..stands.len())
                .filter(|&i| twin_start[i] != stands[i])
                .map(swarm_msgs::topics::drone_name)
                .collect();
            log::warn!(
                "episode {k}: {} {} a cell with another drone short of the start; the plan starts from the nearest free cells",
                moved.join(", "),
                if moved.len() == 1 { "shares" } else { "share" }
            );
        }
        if twin_start != start && !self.args.live {
            log::warn!(
                "episode {k}: the twin did not reach the start cells in {:.0} s; it starts from where it is",
                limit.as_secs_f64()
            );
        }
        Ok(twin_start)
    }
}

/// One episode while it is flown.
struct Episode<'a> {
    /// Episode (0-based, of this replay).
    k: usize,
    bag_episode: Option<u32>,
    /// The recorded cells (`--bag`).
    recorded: Option<Track>,
    /// The cells the episode starts from.
    start: Vec<Cell>,
    start_matched: bool,
    planner: Planner<'a>,
    twin_track: Track,
    observed_track: Track,
    /// The twin's positions, `[drone][pose]`.
    positions: Vec<Vec<Vector3<f64>>>,
    /// The observed swarm's cell centres, `[drone][step]`.
    observed_positions: Vec<Vec<Vector3<f64>>>,
    /// The recorded poses of a swarm that does not hover, `[step][agent]`.
    recorded_m: Vec<Vec<Point>>,
    /// The twin's positions at each control step, `[step][agent]`.
    twin_m: Vec<Vec<Point>>,
    off_plan: usize,
    step: usize,
    /// Goals the last plan held (not one cell from their drone).
    replaced: usize,
}

impl<'a> Episode<'a> {
    /// Episode `k` from `(bag episode, recorded cells, start)`, the twin
    /// planned from `twin_start`; its first goals go out.
    fn begin(
        flight: &Flight<'_>,
        model: &'a PolicyModel,
        link: &mut Link,
        k: usize,
        (bag_episode, recorded, start): (Option<u32>, Option<Track>, Vec<Cell>),
        twin_start: Vec<Cell>,
    ) -> anyhow::Result<Self> {
        let mut planner = Planner::new(
            flight.scenario,
            model,
            &twin_start,
            flight.args.seed.wrapping_add(k as u64),
        )?;
        let positions = link
            .twin_at
            .iter()
            .map(|p| p.iter().copied().collect())
            .collect();
        let observed_positions = start
            .iter()
            .map(|&c| vec![flight.world.goal_position(c)])
            .collect();
        let (goals, replaced) = next_goals(&mut planner, &flight.world, &twin_start)?;
        link.send_goals(&goals);
        let twin_m = vec![planar(&link.twin_at)];
        Ok(Self {
            recorded_m: Vec::new(),
            twin_m,
            k,
            bag_episode,
            recorded,
            start_matched: twin_start == start,
            twin_track: vec![twin_start],
            observed_track: vec![start.clone()],
            start,
            planner,
            positions,
            observed_positions,
            off_plan: 0,
            step: 0,
            replaced,
        })
    }

    /// Control periods until the planner is done or replay is stopped: a tick,
    /// the tracks, the comparison published.
    async fn fly(
        &mut self,
        flight: &Flight<'_>,
        link: &mut Link,
        comparison: &mut RunningComparison,
        flown: &mut Flown,
    ) -> anyhow::Result<()> {
        while !link.stopped() {
            if self.replaced > 0 {
                log::warn!(
                    "{} goal(s) were not one cell from their drone; held instead",
                    self.replaced
                );
            }
            link.wait(flight.period).await;
            self.step += 1;
            let (more, twin_now) = self.tick(flight, link, flown)?;
            self.record(flight, link, comparison, twin_now)?;
            let m = self.measure(flight.scenario, comparison, flown)?;
            let metrics = link.metrics.publish(metrics_message(&m, self.off_plan));
            let markers = link.markers.publish(markers_message(
                flight.scenario,
                &flight.world,
                &self.positions,
                &self.observed_positions,
            ));
            let failures = [
                (METRICS_TOPIC, metrics.err().map(|e| format!("{e:?}"))),
                (MARKERS_TOPIC, markers.err().map(|e| format!("{e:?}"))),
            ];
            for (topic, error) in failures {
                if let Some(e) = error {
                    flown.unsent += 1;
                    if flown.unsent <= 3 {
                        log::warn!("step {}: {topic} was not sent ({e})", self.step);
                    }
                }
            }
            flown.metrics.push(m);
            if !more {
                break;
            }
        }
        Ok(())
    }

    /// The control tick, from the twin's cells to the next goals sent (timed);
    /// everything else (tracks, metrics, markers) waits until after it. Returns
    /// whether the episode goes on, and the twin's cells.
    fn tick(
        &mut self,
        flight: &Flight<'_>,
        link: &mut Link,
        flown: &mut Flown,
    ) -> anyhow::Result<(bool, Vec<Cell>)> {
        let seen = Instant::now();
        let twin_now =
            cells_of(&flight.map, &link.twin_at).context("the twin's poses left the arena")?;
        if !self.planner.arrived(&twin_now)? {
            self.off_plan += 1;
        }
        let more = !self.planner.done();
        if more {
            let (goals, held) = next_goals(&mut self.planner, &flight.world, &twin_now)?;
            link.send_goals(&goals);
            flown.ticks_ms.push(seen.elapsed().as_secs_f64() * 1e3);
            self.replaced = held;
        }
        Ok((more, twin_now))
    }

    /// Both swarms' step into their tracks, trails and running comparison.
    fn record(
        &mut self,
        flight: &Flight<'_>,
        link: &Link,
        comparison: &mut RunningComparison,
        twin_now: Vec<Cell>,
    ) -> anyhow::Result<()> {
        // A drone still crossing into a cell another has not yet left reads
        // as in it: the track, which the comparison walks as the grid world
        // would, gives it the nearest free cell.
        self.twin_track.push(distinct_cells(&flight.map, &twin_now));
        self.twin_m.push(planar(&link.twin_at));
        for (trail, p) in self.positions.iter_mut().zip(&link.twin_at) {
            trail.extend(p.iter().copied());
        }
        let observed_now = match &self.recorded {
            Some(cells) => cells.get(self.step).cloned(),
            None => cells_of(&flight.map, &link.live_at),
        };
        if let Some(c) = observed_now {
            for (trail, &cell) in self.observed_positions.iter_mut().zip(&c) {
                trail.push(flight.world.goal_position(cell));
            }
            self.observed_track.push(c);
            comparison.push_observed(flight.scenario, &self.observed_track)?;
        }
        comparison.push_twin(flight.scenario, &self.twin_track)
    }

    /// The comparison at this step, over earlier episodes and this one so far:
    /// the current tracks join the flown ones for the measurement and leave
    /// again.
    fn measure(
        &mut self,
        scenario: &Scenario,
        comparison: &RunningComparison,
        flown: &mut Flown,
    ) -> anyhow::Result<StepMetrics> {
        flown
            .observed
            .push(std::mem::take(&mut self.observed_track));
        flown.twin.push(std::mem::take(&mut self.twin_track));
        let measured =
            comparison.measure(scenario, (self.k, self.step), &flown.observed, &flown.twin);
        self.twin_track = flown.twin.pop().unwrap_or_default();
        self.observed_track = flown.observed.pop().unwrap_or_default();
        measured
    }

    /// Both swarms' true returns, said on stderr and kept with the tracks in
    /// `flown`.
    fn finish(self, flight: &Flight<'_>, episodes: usize, flown: &mut Flown) -> anyhow::Result<()> {
        let scenario = flight.scenario;
        let (twin_return, observed_return) = (
            track_return(scenario, &self.twin_track)?,
            track_return(scenario, &self.observed_track)?,
        );
        log::info!(target: crate::PROGRESS,
            "episode {} of {episodes}: twin return {twin_return:.2}, observed {observed_return:.2}, {} off-plan steps",
            self.k + 1,
            self.off_plan,
        );

        flown.per_episode.push(EpisodeReport {
            bag_episode: self.bag_episode,
            start: self.start.iter().map(|c| [c.x, c.y]).collect(),
            start_matched: self.start_matched,
            twin_return,
            observed_return,
            off_plan_steps: self.off_plan,
        });
        if !self.recorded_m.is_empty() {
            let steps = self.observed_track.len().min(self.recorded_m.len());
            let mut recorded = self.recorded_m;
            recorded.truncate(steps);
            flown.observed_m.push(recorded);
            flown.twin_m.push(self.twin_m);
        }
        flown.twin.push(self.twin_track);
        flown.observed.push(self.observed_track);
        flown.twin_positions.push(self.positions);
        Ok(())
    }
}

/// The drones' (x, y) positions, metres (the origin for one not heard yet,
/// which the wait for the twin's poses rules out).
fn planar(at: &[Option<Vector3<f64>>]) -> Vec<Point> {
    at.iter()
        .map(|p| p.map_or([0.0, 0.0], |p| [p.x, p.y]))
        .collect()
}
