"""ROS 2 launch file for labs with ROS 2 installed:

    ros2 launch launch_scripts/swarmtwin.launch.py mode:=record bag:=flight1
    ros2 launch launch_scripts/swarmtwin.launch.py mode:=replay model:=model bag:=flight1
    ros2 launch launch_scripts/swarmtwin.launch.py mode:=live model:=model
    ros2 launch launch_scripts/swarmtwin.launch.py mode:=pipeline sim:=true bag:=b model:=m

mode:=record    starts the observer (and, with sim:=true, the black-box swarm);
mode:=replay    starts the twin and replays `model` beside the episodes of `bag`;
mode:=live      starts the twin and replays `model` beside the live robots;
mode:=pipeline  records `bag` until the swarm goes quiet for `idle` seconds (or
                `duration` seconds pass), then starts the reconstruction node on it
                (progress on /reconstruct/status, the model folder `model`
                announced on /reconstruct/model) with the twin and a replay that
                flies the announced model beside the bag; ends with the report.
Each node is the `swarmtwin` binary (set swarmtwin:=PATH if it is not on PATH).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, ExecuteProcess, RegisterEventHandler
from launch.conditions import IfCondition
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import (
    AndSubstitution, EqualsSubstitution, LaunchConfiguration, NotEqualsSubstitution)


def generate_launch_description():
    exe = LaunchConfiguration("swarmtwin")
    scenario = LaunchConfiguration("scenario")
    scale = LaunchConfiguration("time_scale")
    mode = LaunchConfiguration("mode")
    record = IfCondition(EqualsSubstitution(mode, "record"))
    pipeline = IfCondition(EqualsSubstitution(mode, "pipeline"))
    sim = IfCondition(LaunchConfiguration("sim"))
    replay = IfCondition(EqualsSubstitution(mode, "replay"))
    live = IfCondition(EqualsSubstitution(mode, "live"))
    not_recording = IfCondition(AndSubstitution(
        NotEqualsSubstitution(mode, "record"), NotEqualsSubstitution(mode, "pipeline")))
    return LaunchDescription(arguments() + [
        ExecuteProcess(
            name="swarmtwin_observer", condition=record, output="screen",
            cmd=[exe, "observe", "--out", LaunchConfiguration("bag"),
                 "--topics", LaunchConfiguration("topics")]),
        ExecuteProcess(
            name="swarmtwin_swarm", condition=sim,
            output="screen",
            cmd=[exe, "swarm", "--scenario", scenario, "--time-scale", scale, "--delay", "3",
                 "--episodes", LaunchConfiguration("episodes")]),
        ExecuteProcess(
            name="swarmtwin_twin", condition=not_recording, output="screen",
            cmd=[exe, "twin", "--scenario", scenario, "--time-scale", scale]),
        ExecuteProcess(
            name="swarmtwin_replay", condition=replay, output="screen",
            cmd=[exe, "replay", "--model", LaunchConfiguration("model"),
                 "--bag", LaunchConfiguration("bag"), "--time-scale", scale,
                 "--out", LaunchConfiguration("report")]),
        ExecuteProcess(
            name="swarmtwin_replay_live", condition=live, output="screen",
            cmd=[exe, "replay", "--model", LaunchConfiguration("model"), "--live",
                 "--time-scale", scale, "--out", LaunchConfiguration("report")]),
    ] + chain(exe, scenario, scale, pipeline))


def arguments():
    return [
        DeclareLaunchArgument("swarmtwin", default_value="swarmtwin"),
        DeclareLaunchArgument("mode", default_value="record", choices=["record", "replay", "live", "pipeline"]),
        DeclareLaunchArgument("scenario", default_value="aggregation"),
        DeclareLaunchArgument("time_scale", default_value="1"),
        DeclareLaunchArgument("bag", default_value="swarmtwin_bag"),
        DeclareLaunchArgument("model", default_value="model"),
        DeclareLaunchArgument("report", default_value="replay-report"),
        DeclareLaunchArgument("sim", default_value="false"),
        DeclareLaunchArgument("topics", default_value="/cf*/pose,/cf*/odom,/tf,/arena/*"),
        DeclareLaunchArgument("episodes", default_value="10"),
        DeclareLaunchArgument("idle", default_value="5"),
        DeclareLaunchArgument("duration", default_value="86400"),
        DeclareLaunchArgument("train_episodes", default_value="3000"),
        DeclareLaunchArgument("replay_episodes", default_value="3"),
    ]


def chain(exe, scenario, scale, pipeline):
    """mode:=pipeline: observe -> reconstruct node -> twin + replay of the model it announces."""
    observer = ExecuteProcess(
        name="swarmtwin_observer", condition=pipeline, output="screen",
        cmd=[exe, "observe", "--out", LaunchConfiguration("bag"),
             "--topics", LaunchConfiguration("topics"), "--quiet",
             "--until-idle", LaunchConfiguration("idle"),
             "--duration", LaunchConfiguration("duration")])
    reconstruct = ExecuteProcess(
        name="swarmtwin_reconstruct", output="screen",
        cmd=[exe, "reconstruct", "--node", "--scenario", scenario,
             "--bag", LaunchConfiguration("bag"), "--out", LaunchConfiguration("model"),
             "--demos", LaunchConfiguration("episodes"),
             "--episodes", LaunchConfiguration("train_episodes")])
    twin = ExecuteProcess(
        name="swarmtwin_twin", output="screen",
        cmd=[exe, "twin", "--scenario", scenario, "--time-scale", scale, "--quiet"])
    replay = ExecuteProcess(
        name="swarmtwin_replay", output="screen",
        cmd=[exe, "replay", "--model-topic", "/reconstruct/model",
             "--bag", LaunchConfiguration("bag"), "--time-scale", scale,
             "--episodes", LaunchConfiguration("replay_episodes"),
             "--out", LaunchConfiguration("report")])
    return [
        observer,
        # The recording is finished: learn from it, and fly what is announced.
        RegisterEventHandler(OnProcessExit(
            target_action=observer, on_exit=[reconstruct, twin, replay])),
        # The replay wrote its report: the chain is done (the reconstruction node,
        # which stays up for late subscribers, and the twin stop with it).
        RegisterEventHandler(OnProcessExit(
            target_action=replay, on_exit=[EmitEvent(event=Shutdown(reason="replay finished"))])),
        # A failed reconstruction announces nothing: stop rather than wait.
        RegisterEventHandler(OnProcessExit(
            target_action=reconstruct,
            on_exit=[EmitEvent(event=Shutdown(reason="reconstruction ended"))])),
    ]
