# Parameters of executor_node (ros2 run poke_planner executor_node --ros-args --params-file
# config/executor.yaml). Every parameter is read once at start-up and is read-only afterwards:
# restart the node to change one. A value of the wrong type or outside its range stops the
# node with an error naming it; a number parameter also takes an integer (600 means 600.0).
# The defaults below are those of poke_planner.nodes.executor_node.ExecutorParameters; a
# test keeps the two in step.
executor_node:
  ros__parameters:
    # --- closed loop (SPEC §6) ------------------------------------------------------------
    # After each poke the observed object pose is compared with the pose the plan predicted;
    # farther than replan_position_m (m) or turned more than replan_yaw_deg (degrees) means
    # replanning from the observed pose. 5 cm and 10° are the journal's thresholds.
    replan_position_m: 0.05
    replan_yaw_deg: 10.0
    # Replans allowed per goal; needing one more ends the goal FAILED. 10: a run that is
    # still off its plan after ten fresh plans is not converging.
    max_replans: 10
    # Goal region radius (m) around the goal position (yaw is free). It is sent as the
    # tolerance of every plan request, so the planner plans into the same region the executor
    # tests for success. 0.05 m: the scenarios' tolerance and the planner's default.
    goal_tolerance: 0.05

    # --- time limits (s) ------------------------------------------------------------------
    # Overall limit per goal, planning and execution together. 600 s: above the paper's
    # 240 s planning limit plus a few replans.
    goal_timeout_s: 600.0
    # Longest wait for one plan, retries while the planner is busy included. 300 s: above
    # the planner's default time budget (240 s).
    planner_timeout_s: 300.0
    # Longest wait for the plan_poke service to be available before a goal fails.
    planner_wait_s: 5.0
    # The arm driver (sim bridge) counts as gone when it has published no object pose and
    # no strike status for this long, or has not answered a strike (ACCEPTED or REFUSED)
    # within it. 5 s: poses come at >= 30 Hz, so this is many missed samples.
    driver_timeout_s: 5.0
    # Longest one strike may take from command to DONE: moving, striking, retracting and
    # the object sliding to rest. 30 s: a few times a strike paced in real time.
    strike_timeout_s: 30.0
    # Used only if a DONE strike status reports no resting pose: the observed pose is then
    # the first /poke/object_pose received this long after DONE (tracker latency).
    rest_wait_s: 0.2
