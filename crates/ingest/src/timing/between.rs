//! What robots that stay tracked between runs do there: fly straight to the
//! next run's starts, over several cells at once, or land and take off again.
//! Either ends an episode without a silence of the poses.

use serde::Serialize;

use super::robot::{Landing, Moved};

/// A move (hover to hover) at least this many typical moves long may be part
/// of a flight to the next runs' starts: a swarm's own actions move one cell
/// (an L of two moves without a hover between them covers 1.4)...
const FLIGHT_MOVES: f64 = 1.75;
/// ...and one of them must be at least this many moves long (two moves in a
/// row without a hover cover two): no control step of a swarm that moves
/// cell to cell takes a robot so far, so one robot's such move is a flight
/// even when the others' next starts lie near where they are.
const FLIGHT_FARTHEST_MOVES: f64 = 2.5;

/// Why an episode ended without a marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Every robot's poses fell silent, and the robots reappeared elsewhere.
    Silence,
    /// Several robots jumped at once, far faster than any move (a reset of a
    /// simulation, or of the recording).
    Reset,
    /// Several robots flew at once over several cells, as to the next run's
    /// starts.
    Flight,
    /// Several robots landed (and took off again).
    Landing,
}

impl Split {
    /// What it is, for a sentence.
    pub fn describe(self) -> &'static str {
        match self {
            Split::Silence => "a silence of the poses",
            Split::Reset => "a reset (the robots jumped)",
            Split::Flight => "a flight to the next starts",
            Split::Landing => "a landing",
        }
    }
}

/// The robots between two runs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Transition {
    /// When the first of them left its hover or its hover height, seconds
    /// from the estimator's origin.
    pub depart: f64,
    /// When the last of them had settled at its next start or was back at
    /// hover height; `None` for robots that landed and never took off again.
    pub arrive: Option<f64>,
    /// A landing, if any robot landed; else a flight.
    pub kind: Split,
}

/// What several robots did at once: a stretch of each, `(robot, from,
/// until)`, `until` `None` for one without an end.
type Stretch = (usize, f64, Option<f64>);

/// Stretches (sorted by their start) that overlap in time (or follow within
/// `join_s`), grouped: `(from, until, robots that took part, indices of the
/// members)` of each group.
fn together(stretches: &[Stretch], join_s: f64) -> Vec<(f64, Option<f64>, usize, Vec<usize>)> {
    let mut out = Vec::new();
    let mut k = 0;
    while k < stretches.len() {
        let (_, from, mut until) = stretches[k];
        let mut j = k + 1;
        while j < stretches.len() && until.is_none_or(|u| stretches[j].1 <= u + join_s) {
            until = match (until, stretches[j].2) {
                (Some(a), Some(b)) => Some(a.max(b)),
                _ => None,
            };
            j += 1;
        }
        let mut who: Vec<usize> = stretches[k..j].iter().map(|s| s.0).collect();
        who.sort_unstable();
        who.dedup();
        out.push((from, until, who.len(), (k..j).collect()));
        k = j;
    }
    out
}

/// The flights and landings of the swarm between runs: a flight of long moves
/// at once ([`FLIGHT_MOVES`]), one of them longer still
/// ([`FLIGHT_FARTHEST_MOVES`]); a landing of at least two robots (and half
/// the swarm of `robots`); a landing followed within `join_s` by a flight
/// (the take-off, then the flight to the next starts) is one transition.
pub(super) fn transitions(
    moves: &[(usize, Moved)],
    landings: &[(usize, Landing)],
    typical_move_m: Option<f64>,
    robots: usize,
    join_s: f64,
) -> Vec<Transition> {
    let long: Vec<(usize, Moved)> = typical_move_m
        .map(|typical| {
            moves
                .iter()
                .copied()
                .filter(|(_, m)| m.length_m >= FLIGHT_MOVES * typical)
                .collect()
        })
        .unwrap_or_default();
    let farthest = FLIGHT_FARTHEST_MOVES * typical_move_m.unwrap_or(f64::INFINITY);
    let mut long = long;
    long.sort_by(|a, b| a.1.left.total_cmp(&b.1.left));
    let flights: Vec<Stretch> = long
        .iter()
        .map(|&(r, m)| (r, m.left, Some(m.arrived)))
        .collect();
    let flights = together(&flights, 0.0)
        .into_iter()
        .filter(|g| g.3.iter().any(|&k| long[k].1.length_m >= farthest))
        .map(|(depart, arrive, _, _)| Transition {
            depart,
            arrive,
            kind: Split::Flight,
        });
    let need = robots.clamp(1, 2).max(robots.div_ceil(2));
    let mut downs: Vec<Stretch> = landings.iter().map(|&(r, l)| (r, l.down, l.up)).collect();
    downs.sort_by(|a, b| a.1.total_cmp(&b.1));
    let downs = together(&downs, 0.0)
        .into_iter()
        .filter(|g| g.2 >= need)
        .map(|(depart, arrive, _, _)| Transition {
            depart,
            arrive,
            kind: Split::Landing,
        });
    let mut all: Vec<Transition> = flights.chain(downs).collect();
    all.sort_by(|a, b| a.depart.total_cmp(&b.depart));
    let mut merged: Vec<Transition> = Vec::new();
    for t in all {
        match merged.last_mut() {
            Some(last) if last.arrive.is_none_or(|a| t.depart <= a + join_s) => {
                last.arrive = match (last.arrive, t.arrive) {
                    (Some(a), Some(b)) => Some(a.max(b)),
                    _ => None,
                };
                if t.kind == Split::Landing {
                    last.kind = Split::Landing;
                }
            }
            _ => merged.push(t),
        }
    }
    merged
}

#[cfg(test)]
mod tests {
    use super::*;

    fn moved(length_m: f64, left: f64, arrived: f64) -> Moved {
        Moved {
            length_m,
            left,
            arrived,
        }
    }

    #[test]
    fn long_moves_of_several_robots_at_once_are_a_flight() {
        let moves = vec![
            (0, moved(0.3, 1.0, 3.0)),
            (1, moved(0.3, 1.0, 3.0)),
            // Two robots over several cells at once: a flight.
            (0, moved(1.2, 10.0, 14.0)),
            (1, moved(0.9, 10.1, 13.0)),
            (2, moved(0.3, 10.0, 12.0)),
            // One robot alone over two cells: an L of the swarm's own moves.
            (2, moved(0.6, 30.0, 34.0)),
            // One robot alone over several cells, the others near their next
            // starts: a flight.
            (1, moved(1.2, 50.0, 54.0)),
        ];
        let t = transitions(&moves, &[], Some(0.3), 3, 2.0);
        assert_eq!(
            t,
            vec![
                Transition {
                    depart: 10.0,
                    arrive: Some(14.0),
                    kind: Split::Flight
                },
                Transition {
                    depart: 50.0,
                    arrive: Some(54.0),
                    kind: Split::Flight
                }
            ]
        );
        // Without a typical move, no move is long.
        assert!(transitions(&moves, &[], None, 3, 2.0).is_empty());
    }

    #[test]
    fn a_landing_then_a_flight_is_one_transition() {
        let landings = vec![
            (
                0,
                Landing {
                    down: 20.0,
                    up: Some(27.0),
                },
            ),
            (
                1,
                Landing {
                    down: 20.1,
                    up: Some(27.1),
                },
            ),
            (
                0,
                Landing {
                    down: 60.0,
                    up: None,
                },
            ),
            (
                1,
                Landing {
                    down: 60.0,
                    up: None,
                },
            ),
        ];
        let moves = vec![(0, moved(1.5, 27.5, 32.0)), (1, moved(1.2, 27.6, 31.0))];
        let t = transitions(&moves, &landings, Some(0.3), 2, 2.0);
        assert_eq!(
            t,
            vec![
                Transition {
                    depart: 20.0,
                    arrive: Some(32.0),
                    kind: Split::Landing
                },
                Transition {
                    depart: 60.0,
                    arrive: None,
                    kind: Split::Landing
                }
            ]
        );
    }
}
