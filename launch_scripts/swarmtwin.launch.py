"""ROS 2 launch file for labs with ROS 2 installed:

    ros2 launch launch_scripts/swarmtwin.launch.py mode:=record bag:=flight1
    ros2 launch launch_scripts/swarmtwin.launch.py mode:=replay model:=model bag:=flight1
    ros2 launch launch_scripts/swarmtwin.launch.py mode:=live model:=model

mode:=record  starts the observer (and, with sim:=true, the black-box swarm);
mode:=replay  starts the twin and replays `model` beside the episodes of `bag`;
mode:=live    starts the twin and replays `model` beside the live robots.
Each node is the `swarmtwin` binary (set swarmtwin:=PATH if it is not on PATH).
"""

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.conditions import IfCondition
from launch.substitutions import EqualsSubstitution, LaunchConfiguration, NotEqualsSubstitution


def generate_launch_description():
    exe = LaunchConfiguration("swarmtwin")
    scenario = LaunchConfiguration("scenario")
    scale = LaunchConfiguration("time_scale")
    mode = LaunchConfiguration("mode")
    record = IfCondition(EqualsSubstitution(mode, "record"))
    replay = IfCondition(EqualsSubstitution(mode, "replay"))
    live = IfCondition(EqualsSubstitution(mode, "live"))
    not_record = IfCondition(NotEqualsSubstitution(mode, "record"))
    return LaunchDescription([
        DeclareLaunchArgument("swarmtwin", default_value="swarmtwin"),
        DeclareLaunchArgument("mode", default_value="record", choices=["record", "replay", "live"]),
        DeclareLaunchArgument("scenario", default_value="aggregation"),
        DeclareLaunchArgument("time_scale", default_value="1"),
        DeclareLaunchArgument("bag", default_value="swarmtwin_bag"),
        DeclareLaunchArgument("model", default_value="model"),
        DeclareLaunchArgument("report", default_value="replay-report"),
        DeclareLaunchArgument("sim", default_value="false"),
        DeclareLaunchArgument("topics", default_value="/cf*/pose,/cf*/odom,/tf,/arena/*"),
        ExecuteProcess(
            name="swarmtwin_observer", condition=record, output="screen",
            cmd=[exe, "observe", "--out", LaunchConfiguration("bag"),
                 "--topics", LaunchConfiguration("topics")]),
        ExecuteProcess(
            name="swarmtwin_swarm", condition=IfCondition(LaunchConfiguration("sim")),
            output="screen",
            cmd=[exe, "swarm", "--scenario", scenario, "--time-scale", scale, "--delay", "3"]),
        ExecuteProcess(
            name="swarmtwin_twin", condition=not_record, output="screen",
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
    ])
