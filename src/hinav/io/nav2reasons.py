"""Why nav2 parameters without a counterpart in hinav are left out (:mod:`hinav.io.nav2params`).

Each entry is the reason printed beside the key in ``hinav run --nav2-params``'s list of
unmapped keys.
"""

from __future__ import annotations

NO_COUNTERPART_DWB = {
    "debug_trajectory_details": "debug publishing; use `hinav run --trace`",
    "publish_evaluation": "debug publishing; use `hinav run --trace`",
    "publish_global_plan": "debug publishing; the bag (`--bag`) has /plan",
    "publish_transformed_plan": "debug publishing; no counterpart",
    "publish_local_plan": "debug publishing; the bag (`--bag`) has /local_plan",
    "publish_trajectories": "debug publishing; use `hinav run --trace`",
    "publish_cost_grid_pc": "debug publishing; no counterpart",
    "marker_lifetime": "debug publishing; no counterpart",
    "transform_tolerance": "TF timing; hinav's simulator has no TF delays",
    "trans_stopped_velocity": "DWB's stopped check; hinav's goal checker uses position only",
    "rot_stopped_velocity": "DWB's stopped check; hinav's goal checker uses position only",
    "short_circuit_trajectory_evaluation": "DWB evaluation shortcut; hinav scores all samples",
    "stateful": "DWB goal-checker latch; no counterpart",
    "prune_plan": "hinav projects the robot on the global path instead of pruning it",
    "prune_distance": "hinav projects the robot on the global path instead of pruning it",
    "forward_prune_distance": "hinav projects the robot on the global path instead of pruning it",
    "shorten_transformed_plan": "no counterpart",
    "include_last_point": "hinav's rollouts always include the last point",
    "linear_granularity": "hinav steps rollouts by time (planner.dwa.rollout_step), not distance",
    "angular_granularity": "hinav steps rollouts by time (planner.dwa.rollout_step), not angle",
    "discretize_by_time": "read to choose time_granularity; hinav always steps by time",
    "trajectory_generator_name": "hinav has one trajectory generator (the DWA's arcs)",
    "goal_checker_name": "hinav's goal checker is sim.goal_tolerance",
    "min_speed_xy": "hinav samples speeds down to zero (no translational deadband)",
    "min_speed_theta": "hinav samples yaw rates down to zero (no rotational deadband)",
    "critics": "DWB critics; hinav's DWA scores with the paper's critics (planner.dwa.critics)",
    "default_critic_namespaces": "DWB critics; no counterpart",
    "xy_goal_tolerance": "DWB's legacy copy; hinav reads goal_checker.xy_goal_tolerance",
    "yaw_goal_tolerance": "DWB's legacy copy; hinav reads goal_checker.yaw_goal_tolerance",
}

LOCAL_COSTMAP = (
    "hinav's local planner uses exact clearances to the scan points, not an inflated local "
    "costmap (the robot's safety_margin keeps the distance)"
)
CONTROLLER_REASONS = {
    "use_sim_time": "ROS clock; hinav's simulator has its own clock",
    "min_x_velocity_threshold": "odometry deadband; hinav uses the measured velocity as is",
    "min_y_velocity_threshold": "odometry deadband; hinav uses the measured velocity as is",
    "min_theta_velocity_threshold": "odometry deadband; hinav uses the measured velocity as is",
    "failure_tolerance": "hinav's tracker owns its fallback policy",
    "speed_limit_topic": "ROS plumbing; no counterpart",
    "odom_topic": "ROS plumbing; see `hinav ros2` topics",
    "enable_stamped_cmd_vel": "ROS plumbing; `hinav ros2` publishes geometry_msgs/Twist",
}
COSTMAP_REASONS = {
    "use_sim_time": "ROS clock; hinav's simulator has its own clock",
    "update_frequency": "hinav updates its obstacle view every control cycle",
    "publish_frequency": "ROS plumbing; no counterpart",
    "global_frame": "ROS frame; hinav works in the world frame",
    "robot_base_frame": "ROS frame; hinav works in the world frame",
    "rolling_window": "hinav's local clearance grid is always centred on the robot",
    "width": "hinav's local clearance grid spans the DWA's rollouts",
    "height": "hinav's local clearance grid spans the DWA's rollouts",
    "resolution": "hinav's local clearance grid: planner.dwa.field_resolution",
    "plugins": "read to find the layers",
    "footprint_padding": "hinav keeps robot.safety_margin from obstacles instead of padding",
    "always_send_full_costmap": "ROS plumbing; no counterpart",
    "transform_tolerance": "TF timing; hinav's simulator has no TF delays",
    "unknown_cost_value": "hinav keeps nav2's unknown value (255)",
}
PLANNER_REASONS = {
    "use_sim_time": "ROS clock; hinav's simulator has its own clock",
    "planner_plugins": "read to find the planner plugin",
    "action_server_result_timeout": "ROS plumbing; no counterpart",
    "costmap_update_timeout": "ROS plumbing; no counterpart",
}

__all__ = [
    "CONTROLLER_REASONS",
    "COSTMAP_REASONS",
    "LOCAL_COSTMAP",
    "NO_COUNTERPART_DWB",
    "PLANNER_REASONS",
]
