#!/usr/bin/env python3
"""Foreign swarms: recordings of robots that swarmtwin never flew.

Python controllers with state choose each robot's next cell on the control grid
(10 x 10 cells of 0.3 m from the arena's corner, at (0, 0) or, as Crazyswarm2
centres its arena, at (-1.5, -1.5); the five actions of swarm_sim's
`ACTION_DELTAS`: stay, +x, -x, +y, -y; robots never share a cell, a blocked robot
stays, nobody leaves the grid or enters the two hovering UAVs' cells). A motion
profile of this module's own (smoothstep between cell centres over 1.5 s, then
hover, 1 mm Gaussian noise; a smoothstep climb to 0.5 m during take-off) turns
the cells into poses, and the `rosbags` library writes them as a rosbag2 MCAP bag.
Each named preset varies the timing or the naming the way another lab's tools
would; `truth.json` beside each bag holds what the controllers chose.

Layout of `write`: OUT/PRESET/bag/ (the rosbag2 folder) and OUT/PRESET/truth.json.

Usage:
  foreign_swarms.py list
  foreign_swarms.py write PRESET OUT [--seed K] [--episodes N]
  foreign_swarms.py verify OUT/PRESET     (reads the bag back with mcap and rosbags:
                                           foreign_check.verify)
"""

import argparse
import json
import math
import random
import sys
from collections import deque
from dataclasses import asdict, dataclass, replace
from pathlib import Path

GRID = 10
CELL_M = 0.3
HOVER_M = 0.5
MOVE_S = 1.5
NOISE_M = 0.001
# The aggregation scenario's two hovering UAVs: published as /arena/entities, and
# cells the foreign controllers never enter.
ENTITY_CELLS = ((2, 7), (7, 2))
HOME_CELLS = ((7, 7), (8, 7), (7, 8))
# swarm_sim::ACTION_DELTAS: 0 stay, 1 +x, 2 -x, 3 +y, 4 -y.
ACTION_DELTAS = ((0, 0), (1, 0), (-1, 0), (0, 1), (0, -1))
BAG_START_NS = 1_760_000_000 * 10**9
# Crazyflies named by radio id: agents in the order of their numbers, as
# swarmtwin orders robots (a sort by name would put cf17 and cf231 before cf5).
RADIO_IDS = (5, 17, 231, 240, 1000)
# motion_capture_tracking_interfaces, as IMRCLab/motion_capture_tracking defines it.
NAMED_POSE_MSG = "string name\ngeometry_msgs/Pose pose\n"
NAMED_POSE_ARRAY_MSG = "std_msgs/Header header\nNamedPose[] poses\n"
# A lab's own motion-capture type, which swarmtwin has no code for: it must be
# read from the schema the bag stores (fields of every size, to test alignment).
BODY_MSG = ("string label\nuint8 tracked\nfloat32 residual_mm\ngeometry_msgs/Pose pose\n"
            "float64[3] velocity\n")
BODIES_MSG = "std_msgs/Header header\nuint16 frame_number\nBody[] bodies\nbool complete\n"


@dataclass(frozen=True)
class Preset:
    """One foreign swarm's timing, naming and behaviour."""

    name: str
    period_s: float = 6.0
    takeoff_s: float = 3.0
    rate_hz: float = 20.0
    steps: int = 50
    episodes: int = 3
    robots: int = 3
    naming: str = "cf"  # "cf": /cf1/pose.. ; "robot": robot_0.. ; "radio": cf231, cf5, cf17..
    source: str = "pose"  # "pose": PoseStamped topics; "tf": TFMessage on /tf; "named":
    #                       one NamedPoseArray on /poses, as motion_capture_tracking publishes;
    #                       "bodies": one lab_mocap_msgs/msg/Bodies on /bodies (a type of the
    #                       lab's own); "covariance": PoseWithCovarianceStamped per robot
    markers: bool = True  # /arena/episode before each episode
    entities: bool = True  # /arena/entities at each episode start
    first_marker: int = 0  # the first /arena/episode value
    stop_early_s: float = 0.0  # poses stop this long before each episode's end
    pause_s: float = 0.05  # no poses between an episode's last pose and the next's first
    # What the robots do between runs: "pause" (no poses for pause_s); "reset" (the
    # motion capture runs on while every robot flies straight to its next start over
    # several cells at reset_speed_mps, then hovers reset_hover_s before the run's
    # first goal); "land" (they land over land_s, sit on the floor ground_s, take off
    # over takeoff_s where they landed, then fly to their starts as for "reset");
    # "hover" (the motion capture runs on while the robots hover where the run
    # ended for reset_hover_s, and the next run starts from there).
    between: str = "pause"
    reset_speed_mps: float = 0.4
    reset_hover_s: float = 1.5
    land_s: float = 2.0
    ground_s: float = 3.0
    controllers: tuple = ("gatherer",)  # cycled over the robots
    store: str = "humble"  # rosbags typestore: humble or jazzy
    origin: tuple = (0.0, 0.0)  # the arena's corner (least x and y) in the world frame, metres
    profile: str = "smoothstep"  # a move's shape: linear, smoothstep, minjerk or poly7
    move_s: float = MOVE_S  # seconds a move takes
    noise_m: float = NOISE_M  # standard deviation of the position noise, metres
    # How far the inferred phase may lie from the truth, s.
    phase_tolerance_s: float = 0.1
    # A swarm in continuous space (a flock that never hovers): no cells to check,
    # only that swarmtwin says it does not move cell to cell.
    continuous: bool = False
    # Episode 1's /arena/episode marker comes this late (s), as a recorder's lag.
    late_marker_s: float = 0.0
    # A recording whose runs cannot be told apart from the poses: swarmtwin must
    # refuse it, naming markers or one bag per run, rather than cut it wrongly.
    refuse: bool = False
    description: str = ""

    def robot_names(self):
        """The robots' names as the bag spells them (frames for tf, topic parts else)."""
        if self.naming == "cf":
            return [f"cf{i + 1}" for i in range(self.robots)]
        if self.naming == "radio":
            return [f"cf{r}" for r in RADIO_IDS[:self.robots]]
        return [f"robot_{i}" for i in range(self.robots)]

    def topic(self, i):
        """Robot i's pose topic (PoseStamped sources)."""
        return f"/{self.robot_names()[i]}/pose"

    def flags(self):
        """The swarmtwin flags that name this preset's pose source."""
        if self.source == "named":
            return ["--poses", "/poses"]
        if self.source == "bodies":
            return ["--poses", "/bodies"]
        if self.source == "tf":
            return ["--tf", "robot_*" if self.naming == "robot" else "cf*"]
        if self.naming == "robot":
            return ["--topics", "/robot_*/pose"]
        return []

    def episode_s(self):
        """Nominal seconds of an episode: take-off and every control step."""
        return self.takeoff_s + self.steps * self.period_s


PRESETS = {p.name: p for p in [
    Preset("notakeoff", takeoff_s=0.0, controllers=("gatherer",),
           description="period 6 s, phase 0 (already hovering), markers and entities"),
    Preset("period4", period_s=4.0, takeoff_s=2.0, markers=False, entities=False, pause_s=4.0,
           controllers=("homing",), store="jazzy",
           description="period 4 s, take-off 2 s; no markers, no entities: 4 s pauses"),
    Preset("hz10", rate_hz=10.0, pause_s=2.0, controllers=("walker",),
           description="poses at 10 Hz, markers and entities, 2 s pauses"),
    Preset("lastmissing", stop_early_s=0.3, entities=False, controllers=("gatherer", "walker", "homing"),
           description="each episode's poses stop 0.3 s before its nominal end; markers only"),
    Preset("robotnames", naming="robot", first_marker=1, controllers=("homing",), store="jazzy",
           description="/robot_0/pose.. ; markers counting from 1, entities"),
    Preset("longpause", markers=False, entities=False, pause_s=10.0, controllers=("walker", "gatherer"),
           description="no markers, no entities: 10 s pauses (longer than a period)"),
    Preset("tf", naming="robot", source="tf", markers=False, entities=False, pause_s=5.0,
           controllers=("walker",),
           description="TFMessage on /tf, child frames robot_0.. (one message per robot and a "
                       "foreign frame); no markers: 5 s pauses"),
    Preset("centred", origin=(-1.5, -1.5), controllers=("walker", "gatherer"),
           description="the arena centred on the origin (Crazyswarm2's default), x and y in "
                       "[-1.5, 1.5] m; markers and entities"),
    Preset("mocap100", origin=(-1.5, -1.5), rate_hz=100.0, noise_m=0.002, profile="poly7",
           move_s=2.5, period_s=4.0, takeoff_s=2.0, episodes=2, controllers=("walker", "homing"),
           description="motion capture at 100 Hz with 2 mm noise, Crazyswarm2's go_to "
                       "polynomial over 2.5 s in a 4 s period, centred arena; markers"),
    Preset("namedposes", origin=(-1.5, -1.5), source="named", naming="radio", rate_hz=100.0,
           controllers=("walker", "gatherer"), store="jazzy",
           description="motion_capture_tracking's /poses: one NamedPoseArray at 100 Hz holding "
                       "cf5, cf17, cf231 by name; centred arena, markers and entities"),
    Preset("bodies", origin=(-1.5, -1.5), source="bodies", naming="radio", rate_hz=100.0,
           controllers=("walker", "gatherer"), store="jazzy",
           description="a lab's own motion-capture type (lab_mocap_msgs/msg/Bodies on /bodies: a "
                       "header, a frame number, Body[] with label, flags, residual, pose and "
                       "velocity) at 100 Hz: read from the schema stored in the bag"),
    Preset("covariance", source="covariance", controllers=("homing",), store="humble",
           description="geometry_msgs/PoseWithCovarianceStamped on /cfN/pose, a type read "
                       "from the schema stored in the bag; markers and entities"),
    Preset("flock", origin=(-1.5, -1.5), robots=5, rate_hz=100.0, continuous=True, episodes=2,
           steps=20, description="a flock of five in continuous space: never hovering, "
                                 "0.2-0.4 m/s around a drifting centre, 100 Hz; markers"),
    Preset("resets", origin=(-1.5, -1.5), rate_hz=100.0, noise_m=0.002, profile="minjerk",
           move_s=2.0, period_s=4.0, takeoff_s=2.0, markers=False, entities=False,
           between="reset", controllers=("walker", "gatherer"),
           description="a lab's runs back to back without markers: centred arena, 100 Hz, "
                       "2 mm noise, minimum-jerk moves of 2 s in a 4 s period; between runs "
                       "the robots fly straight to the next starts at 0.4 m/s"),
    Preset("landings", origin=(-1.5, -1.5), rate_hz=200.0, noise_m=0.001, profile="minjerk",
           move_s=2.5, period_s=5.0, takeoff_s=2.5, markers=False, entities=False,
           between="land", controllers=("homing", "walker"), store="jazzy",
           description="runs without markers, a landing between them: 200 Hz, the robots "
                       "land, sit 3 s on the floor with the motion capture running, take off "
                       "where they landed and fly to the next starts"),
    Preset("slow5mm", origin=(-1.5, -1.5), rate_hz=20.0, noise_m=0.005, profile="linear",
           move_s=3.0, period_s=5.0, takeoff_s=2.0, episodes=2, markers=False, entities=False,
           pause_s=4.0, controllers=("walker",),
           description="slow flights under 5 mm noise: 0.1 m/s (3 s a cell at constant speed) "
                       "in a 5 s step, 20 Hz, two runs without markers, 4 s pauses; a waiting "
                       "walk, about one noise width a sample"),
    Preset("slowsweep", rate_hz=20.0, noise_m=0.005, profile="linear", move_s=3.0,
           period_s=6.0, takeoff_s=3.0, episodes=2, controllers=("homing", "walker"),
           description="a homing sweep and a waiting walk at 0.1 m/s under 5 mm noise, 20 Hz, "
                       "6 s steps, two runs with markers and entities"),
    Preset("latemarker", late_marker_s=2.0, controllers=("walker", "homing"), pause_s=2.0,
           description="episode 1's /arena/episode marker 2 s late (a recorder's lag), after "
                       "the run's first poses and take-off: its cells must still be the truth"),
    Preset("hoverpause", origin=(-1.5, -1.5), rate_hz=100.0, noise_m=0.002, profile="minjerk",
           move_s=2.0, period_s=4.0, takeoff_s=2.0, markers=False, entities=False,
           between="hover", reset_hover_s=9.3, controllers=("walker", "gatherer"), refuse=True,
           description="runs back to back without markers, the motion capture running while "
                       "the robots hover 9.3 s where a run ended, the next run starting there: "
                       "no pose tells where one run ends, so swarmtwin must refuse, naming "
                       "markers or one bag per run"),
    Preset("offset", origin=(0.7, -2.1), markers=False, entities=False, pause_s=4.0,
           controllers=("walker",), store="jazzy",
           description="the arena's corner at (0.75, -2.1) m, a third of a cell off any "
                       "grid through 0; no markers: 4 s pauses"),
]}


# ---------------------------------------------------------------- controllers

def inside(c):
    """Whether cell c is on the grid and not a hovering UAV's."""
    return 0 <= c[0] < GRID and 0 <= c[1] < GRID and tuple(c) not in ENTITY_CELLS


def moved(c, a):
    dx, dy = ACTION_DELTAS[a]
    return (c[0] + dx, c[1] + dy)


class Walker:
    """A random walker that avoids the cells it visited in its last few steps."""

    def __init__(self, rng, memory=4):
        self.rng, self.recent = rng, deque(maxlen=memory)

    def reset(self, cell):
        self.recent.clear()
        self.recent.append(cell)

    def act(self, me, cells):
        if self.rng.random() < 0.15:
            return 0
        taken = set(cells) - {me}
        options = [a for a in range(1, 5) if inside(moved(me, a)) and moved(me, a) not in taken]
        fresh = [a for a in options if moved(me, a) not in self.recent]
        pool = fresh or options
        return self.rng.choice(pool) if pool else 0

    def moved_to(self, cell):
        self.recent.append(cell)


def toward(me, goal, taken):
    """Greedy action that shortens the way to `goal`, along the longer axis first."""
    dx, dy = goal[0] - me[0], goal[1] - me[1]
    steps = []
    if dx:
        steps.append((abs(dx), 1 if dx > 0 else 2))
    if dy:
        steps.append((abs(dy), 3 if dy > 0 else 4))
    for _, a in sorted(steps, reverse=True):
        if inside(moved(me, a)) and moved(me, a) not in taken:
            return a
    return 0


class Homing:
    """Goes to the nearest home cell no other robot holds, then waits there for good."""

    def __init__(self, rng, homes=HOME_CELLS):
        self.rng, self.homes, self.home = rng, homes, None

    def reset(self, cell):
        self.home = cell if cell in self.homes else None

    def act(self, me, cells):
        if self.home == me:
            return 0
        taken = set(cells) - {me}
        free = [h for h in self.homes if h not in taken] or list(self.homes)
        goal = min(free, key=lambda h: (abs(h[0] - me[0]) + abs(h[1] - me[1]), h))
        return toward(me, goal, taken)

    def moved_to(self, cell):
        if cell in self.homes:
            self.home = cell


class Gatherer:
    """Moves toward the others' centroid; gathered (a neighbour within 1.5 cells) it
    stays; blocked twice in a row it side-steps at random."""

    def __init__(self, rng):
        self.rng, self.blocked, self.last = rng, 0, None

    def reset(self, cell):
        self.blocked, self.last = 0, cell

    def act(self, me, cells):
        others = [c for c in cells if c != me]
        taken = set(others)
        if any(math.dist(me, c) <= 1.5 for c in others) and self.rng.random() > 0.05:
            return 0
        options = [a for a in range(1, 5) if inside(moved(me, a)) and moved(me, a) not in taken]
        if self.blocked >= 2 and options:
            return self.rng.choice(options)
        cx = sum(c[0] for c in others) / len(others)
        cy = sum(c[1] for c in others) / len(others)
        best = min([0, *options], key=lambda a: (math.dist(moved(me, a), (cx, cy)), a))
        return best

    def moved_to(self, cell):
        self.blocked = self.blocked + 1 if cell == self.last else 0
        self.last = cell


CONTROLLERS = {"walker": Walker, "homing": Homing, "gatherer": Gatherer}


def start_cells(rng, n):
    """n distinct start cells off the hovering UAVs."""
    free = [(x, y) for x in range(GRID) for y in range(GRID) if inside((x, y))]
    return rng.sample(free, n)


def run_episode(preset, controllers, rng, start=None):
    """One episode's cells, `[step][agent]` (step 0 the start, `start` if given), and
    the actions taken."""
    cells = list(start) if start else start_cells(rng, preset.robots)
    for c, cell in zip(controllers, cells):
        c.reset(cell)
    rows, actions = [list(cells)], []
    for _ in range(preset.steps):
        wanted = [c.act(cells[i], cells) for i, c in enumerate(controllers)]
        done = [0] * preset.robots
        order = list(range(preset.robots))
        rng.shuffle(order)  # conflicts resolve in a random order each step
        for i in order:
            target = moved(cells[i], wanted[i])
            if wanted[i] and inside(target) and target not in cells:
                cells[i] = target
                done[i] = wanted[i]
        for i, c in enumerate(controllers):
            c.moved_to(cells[i])
        rows.append(list(cells))
        actions.append(done)
    return rows, actions


def fly(preset, seed):
    """Every episode's cells and actions, from `seed`."""
    rng = random.Random(seed * 1000 + sum(map(ord, preset.name)))
    kinds = [preset.controllers[i % len(preset.controllers)] for i in range(preset.robots)]
    controllers = [CONTROLLERS[k](random.Random(rng.random())) for k in kinds]
    episodes = []
    for _ in range(preset.episodes):
        start = episodes[-1][0][-1] if episodes and preset.between == "hover" else None
        episodes.append(run_episode(preset, controllers, rng, start))
    return kinds, [e[0] for e in episodes], [e[1] for e in episodes]


# ------------------------------------------------------------ motion profile

def centre(c, origin=(0.0, 0.0)):
    """The world position of cell c's centre, for an arena whose corner is `origin`."""
    return (origin[0] + (c[0] + 0.5) * CELL_M, origin[1] + (c[1] + 0.5) * CELL_M)


def smoothstep(s):
    s = min(1.0, max(0.0, s))
    return s * s * (3.0 - 2.0 * s)


def shaped(profile, s):
    """How far along a move is, 0 to 1, at `s` of its duration: linear; smoothstep
    (zero speed at the ends); minimum jerk (zero speed and acceleration); poly7
    (zero speed, acceleration and jerk: the septic polynomial of Crazyswarm2's
    high-level commander's go_to between rest points)."""
    s = min(1.0, max(0.0, s))
    if profile == "linear":
        return s
    if profile == "minjerk":
        return s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)
    if profile == "poly7":
        return s ** 4 * (35.0 - 84.0 * s + 70.0 * s * s - 20.0 * s ** 3)
    return smoothstep(s)


def position(preset, cells, agent, t):
    """Where `agent` is `t` seconds into an episode (no noise): climbing over its start
    cell during take-off, then the goal of step k set at takeoff + (k - 1) * period."""
    if t < preset.takeoff_s:
        x, y = centre(cells[0][agent], preset.origin)
        return x, y, HOVER_M * smoothstep(t / preset.takeoff_s)
    k = min(preset.steps, int((t - preset.takeoff_s) // preset.period_s) + 1)
    since = t - (preset.takeoff_s + (k - 1) * preset.period_s)
    (ax, ay), (bx, by) = (centre(cells[k - 1][agent], preset.origin),
                          centre(cells[k][agent], preset.origin))
    s = shaped(preset.profile, since / preset.move_s)
    return ax + (bx - ax) * s, ay + (by - ay) * s, HOVER_M


def sample_times(preset):
    """Seconds into an episode of every pose sample: from 0 at `rate_hz` up to the
    nominal end, less `stop_early_s`."""
    last = preset.episode_s() - preset.stop_early_s
    count = int(math.floor(last * preset.rate_hz + 1e-9)) + 1
    return [j / preset.rate_hz for j in range(count)]


def flown_between(preset, all_cells):
    """The schedule of a recording whose robots stay tracked between runs: pieces
    (begin, end, where(agent, t)) in seconds from the bag's start, and each run's
    start, `takeoff_s` before its first goal (for the first run, its first pose)."""
    pieces, starts = [], []
    end_of = lambda cells: lambda a, t: position(preset, cells, a, t)  # noqa: E731
    t = 0.0
    for e, cells in enumerate(all_cells):
        if e > 0:
            here = [centre(c, preset.origin) for c in all_cells[e - 1][-1]]
            there = [centre(c, preset.origin) for c in cells[0]]
            if preset.between == "land":
                for span, z in ((preset.land_s, lambda u: HOVER_M * (1.0 - smoothstep(u))),
                                (preset.ground_s, lambda u: 0.0),
                                (preset.takeoff_s, lambda u: HOVER_M * smoothstep(u))):
                    pieces.append((t, t + span, lambda a, tt, t0=t, span=span, z=z:
                                   (*here[a], z((tt - t0) / span))))
                    t += span
            far = max(math.dist(h, g) for h, g in zip(here, there))
            fly_s = 0.0 if preset.between == "hover" else max(2.0, far / preset.reset_speed_mps)

            def flight(a, tt, t0=t, fly_s=fly_s, here=here, there=there):
                s = shaped(preset.profile, (tt - t0) / fly_s) if fly_s > 0 else 1.0
                return (here[a][0] + (there[a][0] - here[a][0]) * s,
                        here[a][1] + (there[a][1] - here[a][1]) * s, HOVER_M)
            pieces.append((t, t + fly_s + preset.reset_hover_s, flight))
            t += fly_s + preset.reset_hover_s
            start = t - preset.takeoff_s
            pieces.append((t, start + preset.episode_s(),
                           lambda a, tt, s0=start, f=end_of(cells): f(a, tt - s0)))
        else:
            start = t
            pieces.append((t, t + preset.episode_s(), lambda a, tt, f=end_of(cells): f(a, tt)))
        starts.append(start)
        t = start + preset.episode_s()
    return pieces, starts


def timeline_flown(preset, all_cells, rng):
    """`timeline` for robots tracked between runs ("reset", "land"): one pose of every
    robot each 1 / rate_hz from the first run's start to the last run's end."""
    pieces, starts = flown_between(preset, all_cells)
    events = [("entities", BAG_START_NS)] if preset.entities else []
    end = pieces[-1][1] - preset.stop_early_s
    k, j = 0, 0
    while j / preset.rate_hz <= end + 1e-9:
        t = j / preset.rate_hz
        while k + 1 < len(pieces) and t >= pieces[k][1] - 1e-12:
            k += 1
        n = preset.noise_m
        poses = []
        for agent in range(preset.robots):
            x, y, z = pieces[k][2](agent, t)
            poses.append((x + rng.gauss(0, n), y + rng.gauss(0, n), z + rng.gauss(0, n)))
        events.append(("poses", BAG_START_NS + round(t * 1e9), poses))
        j += 1
    return events, [BAG_START_NS + round(s * 1e9) for s in starts]


def timeline(preset, all_cells, rng):
    """The events of the whole recording in time order: ("marker", ns, episode),
    ("entities", ns) and ("poses", ns, [(x, y, z) per robot]); and each episode's start."""
    if preset.between != "pause":
        return timeline_flown(preset, all_cells, rng)
    events, starts = [], []
    t0 = BAG_START_NS
    times = sample_times(preset)
    for e, cells in enumerate(all_cells):
        starts.append(t0)
        if preset.markers:
            late = round(preset.late_marker_s * 1e9) if e == 1 else 0
            events.append(("marker", t0 + late, preset.first_marker + e))
        if preset.entities:
            events.append(("entities", t0))
        for t in times:
            ns = t0 + round(t * 1e9)
            poses = []
            for agent in range(preset.robots):
                x, y, z = position(preset, cells, agent, t)
                n = preset.noise_m
                poses.append((x + rng.gauss(0, n), y + rng.gauss(0, n), z + rng.gauss(0, n)))
            events.append(("poses", ns, poses))
        t0 += round((times[-1] + preset.pause_s) * 1e9)
    return events, starts


# ------------------------------------------------------------------- writing

def typestore(preset):
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore({"humble": Stores.ROS2_HUMBLE, "jazzy": Stores.ROS2_JAZZY}[preset.store])
    if preset.source == "named":
        types = get_types_from_msg(NAMED_POSE_MSG, "motion_capture_tracking_interfaces/msg/NamedPose")
        types.update(get_types_from_msg(NAMED_POSE_ARRAY_MSG,
                                        "motion_capture_tracking_interfaces/msg/NamedPoseArray"))
        store.register(types)
    if preset.source == "bodies":
        types = get_types_from_msg(BODY_MSG, "lab_mocap_msgs/msg/Body")
        types.update(get_types_from_msg(BODIES_MSG, "lab_mocap_msgs/msg/Bodies"))
        store.register(types)
    return store


class Messages:
    """Builds this preset's messages from a rosbags typestore."""

    def __init__(self, store):
        self.store, t = store, store.types
        self.Time, self.Header = t["builtin_interfaces/msg/Time"], t["std_msgs/msg/Header"]
        self.Point, self.Quat = t["geometry_msgs/msg/Point"], t["geometry_msgs/msg/Quaternion"]
        self.Pose, self.PoseStamped = t["geometry_msgs/msg/Pose"], t["geometry_msgs/msg/PoseStamped"]
        self.PoseArray, self.UInt32 = t["geometry_msgs/msg/PoseArray"], t["std_msgs/msg/UInt32"]
        self.TF, self.TS = t["tf2_msgs/msg/TFMessage"], t["geometry_msgs/msg/TransformStamped"]
        self.Transform, self.Vec3 = t["geometry_msgs/msg/Transform"], t["geometry_msgs/msg/Vector3"]
        self.NamedPose = t.get("motion_capture_tracking_interfaces/msg/NamedPose")
        self.NamedPoseArray = t.get("motion_capture_tracking_interfaces/msg/NamedPoseArray")
        self.Body, self.Bodies = t.get("lab_mocap_msgs/msg/Body"), t.get("lab_mocap_msgs/msg/Bodies")
        self.PoseCov = t["geometry_msgs/msg/PoseWithCovariance"]
        self.PoseCovStamped = t["geometry_msgs/msg/PoseWithCovarianceStamped"]

    def header(self, ns, frame="world"):
        return self.Header(stamp=self.Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=frame)

    def pose(self, x, y, z):
        return self.Pose(position=self.Point(x=x, y=y, z=z),
                         orientation=self.Quat(x=0.0, y=0.0, z=0.0, w=1.0))

    def pose_stamped(self, ns, p):
        return self.PoseStamped(header=self.header(ns), pose=self.pose(*p))

    def entities(self, ns, origin):
        return self.PoseArray(header=self.header(ns),
                              poses=[self.pose(*centre(c, origin), HOVER_M) for c in ENTITY_CELLS])

    def named_poses(self, ns, names, poses):
        return self.NamedPoseArray(header=self.header(ns), poses=[
            self.NamedPose(name=n, pose=self.pose(*p)) for n, p in zip(names, poses)])

    def bodies(self, ns, frame, names, poses):
        import numpy as np
        return self.Bodies(header=self.header(ns), frame_number=frame % 65536, bodies=[
            self.Body(label=n, tracked=1, residual_mm=0.4, pose=self.pose(*p),
                      velocity=np.zeros(3, dtype=np.float64)) for n, p in zip(names, poses)],
            complete=True)

    def pose_covariance(self, ns, p):
        import numpy as np
        cov = np.zeros(36, dtype=np.float64)
        cov[0] = cov[7] = cov[14] = 1e-6
        return self.PoseCovStamped(header=self.header(ns),
                                   pose=self.PoseCov(pose=self.pose(*p), covariance=cov))

    def tf(self, ns, child, p):
        t = self.TS(header=self.header(ns), child_frame_id=child,
                    transform=self.Transform(translation=self.Vec3(x=p[0], y=p[1], z=p[2]),
                                             rotation=self.Quat(x=0.0, y=0.0, z=0.0, w=1.0)))
        return self.TF(transforms=[t])

    def cdr(self, msg):
        return self.store.serialize_cdr(msg, msg.__msgtype__)


def write_bag(preset, events, path):
    """Writes `events` as a rosbag2 MCAP bag at `path` (which must not exist)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    store = typestore(preset)
    m = Messages(store)
    names = preset.robot_names()
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conn = {}

        def put(topic, msg, ns):
            if topic not in conn:
                conn[topic] = w.add_connection(topic, msg.__msgtype__, typestore=store)
            w.write(conn[topic], ns, m.cdr(msg))

        for n, ev in enumerate(events):
            if ev[0] == "marker":
                put("/arena/episode", m.UInt32(data=ev[2]), ev[1])
            elif ev[0] == "entities":
                put("/arena/entities", m.entities(ev[1], preset.origin), ev[1])
            elif preset.source == "named":
                put("/poses", m.named_poses(ev[1], names, ev[2]), ev[1])
            elif preset.source == "bodies":
                put("/bodies", m.bodies(ev[1], n, names, ev[2]), ev[1])
            elif preset.source == "covariance":
                for i, p in enumerate(ev[2]):
                    put(preset.topic(i), m.pose_covariance(ev[1], p), ev[1])
            elif preset.source == "tf":
                for name, p in zip(names, ev[2]):
                    put("/tf", m.tf(ev[1], name, p), ev[1])
                if n % round(preset.rate_hz) == 0:  # a frame no robot has, now and then
                    put("/tf", m.tf(ev[1], "base_station", (1.5, -0.4, 0.0)), ev[1])
            else:
                for i, p in enumerate(ev[2]):
                    put(preset.topic(i), m.pose_stamped(ev[1], p), ev[1])


def truth_of(preset, seed, kinds, cells, actions, starts):
    return {
        "preset": preset.name,
        "description": preset.description,
        "seed": seed,
        "phase_tolerance_s": preset.phase_tolerance_s,
        "timing": {"control_period_s": preset.period_s, "phase_s": preset.takeoff_s,
                   "steps": preset.steps, "pose_rate_hz": preset.rate_hz,
                   "stop_early_s": preset.stop_early_s, "pause_s": preset.pause_s},
        "robots": preset.robot_names(),
        "origin": list(preset.origin),
        "cell_m": CELL_M,
        "grid": GRID,
        "controllers": kinds,
        "flags": preset.flags(),
        "markers": preset.markers,
        "entities": preset.entities,
        "episode_ids": [preset.first_marker + e if preset.markers else e
                        for e in range(preset.episodes)],
        "episode_start_ns": starts,
        "cells": [[[list(c) for c in row] for row in ep] for ep in cells],
        "actions": actions,
        "preset_fields": asdict(preset),
        "refuse": preset.refuse,
    }


def flock_xy(preset, params, e, r, t):
    """Robot r's noiseless (x, y) at t seconds into episode e of a flock: it
    circles a centre that drifts across the arena, at its own radius and rate."""
    (x0, y0), side = preset.origin, GRID * CELL_M
    cx = x0 + side * (0.5 + 0.25 * math.sin(0.05 * t + e))
    cy = y0 + side * (0.5 + 0.25 * math.cos(0.04 * t + 2 * e))
    a = params["phases"][r] + params["rates"][r] * t
    return cx + params["radii"][r] * math.cos(a), cy + params["radii"][r] * math.sin(a)


def flock_timeline(preset, rng):
    """A flock that never hovers (`flock_xy`), markers at each episode's start.
    Returns the events, the episodes' starts (ns) and each episode's parameters."""
    events, starts, params = [], [], []
    t0 = BAG_START_NS
    times = sample_times(preset)
    for e in range(preset.episodes):
        starts.append(t0)
        if preset.markers:
            late = round(preset.late_marker_s * 1e9) if e == 1 else 0
            events.append(("marker", t0 + late, preset.first_marker + e))
        params.append({
            "phases": [rng.uniform(0, 2 * math.pi) for _ in range(preset.robots)],
            "radii": [rng.uniform(0.2, 0.35) for _ in range(preset.robots)],
            "rates": [rng.uniform(0.8, 1.2) for _ in range(preset.robots)],
        })
        for t in times:
            poses = []
            for r in range(preset.robots):
                x, y = flock_xy(preset, params[e], e, r, t)
                poses.append((x + rng.gauss(0, preset.noise_m), y + rng.gauss(0, preset.noise_m),
                              HOVER_M + rng.gauss(0, preset.noise_m)))
            events.append(("poses", t0 + round(t * 1e9), poses))
        t0 += round((times[-1] + preset.pause_s) * 1e9)
    return events, starts, params


def write(preset, out, seed=7):
    """Writes OUT/PRESET/bag and OUT/PRESET/truth.json; returns (bag path, truth)."""
    folder = Path(out) / preset.name
    folder.mkdir(parents=True, exist_ok=False)
    if preset.continuous:
        events, starts, params = flock_timeline(preset, random.Random(seed + 1))
        bag = folder / "bag"
        write_bag(preset, events, bag)
        truth = truth_of(preset, seed, [], [], [], starts)
        # The truth of a continuous swarm is its poses: flock_xy of these.
        truth["continuous"] = True
        truth["flock"] = params
        truth["episode_s"] = sample_times(preset)[-1]
        (folder / "truth.json").write_text(json.dumps(truth, indent=1))
        return bag, truth
    kinds, cells, actions = fly(preset, seed)
    events, starts = timeline(preset, cells, random.Random(seed + 1))
    bag = folder / "bag"
    write_bag(preset, events, bag)
    truth = truth_of(preset, seed, kinds, cells, actions, starts)
    (folder / "truth.json").write_text(json.dumps(truth, indent=1))
    return bag, truth


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list")
    w = sub.add_parser("write")
    w.add_argument("preset", choices=sorted(PRESETS))
    w.add_argument("out")
    w.add_argument("--seed", type=int, default=7)
    w.add_argument("--episodes", type=int)
    w.add_argument("--controllers", help="comma-separated, cycled over the robots: "
                   + ", ".join(sorted(CONTROLLERS)))
    v = sub.add_parser("verify")
    v.add_argument("folder")
    args = ap.parse_args()
    if args.cmd == "list":
        for p in PRESETS.values():
            print(f"{p.name:12} {p.description}")
        return 0
    if args.cmd == "write":
        preset = PRESETS[args.preset]
        if args.episodes:
            preset = replace(preset, episodes=args.episodes)
        if args.controllers:
            names = tuple(args.controllers.split(","))
            unknown = [n for n in names if n not in CONTROLLERS]
            if unknown:
                ap.error(f"unknown controllers {unknown}: choose from {sorted(CONTROLLERS)}")
            preset = replace(preset, controllers=names)
        bag, truth = write(preset, args.out, args.seed)
        print(f"{bag}: {len(truth['cells'])} episodes of {preset.steps} steps, robots {truth['robots']}")
        return 0
    from foreign_check import verify  # the reading back lives with the checks
    problem, count = verify(args.folder)
    if problem:
        print(f"FAIL {args.folder}: {problem}")
        return 1
    print(f"ok {args.folder}: {count} messages read back; every sample in its truth cell")
    return 0


if __name__ == "__main__":
    sys.exit(main())
