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
    # The last poke of a plan decides the goal: before it, the object's offset from the plan
    # (within the limits above) is carried over to where that poke lands, and if the landing
    # would be less than this far (m) inside the goal region, the executor replans from here
    # instead. 1 cm, the planner's robust_goal_margin: in a disturbed stack run, last pokes
    # sent from 2-3 cm off the plan left the box 0.050-0.053 m from S1's goal, beyond the
    # reach. 0 sends the last poke like any other (the nominal loop of the stack benchmark).
    last_poke_margin_m: 0.01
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
    # The planner counts as gone, and the goal fails at once naming it, when its plan_poke
    # service disappears during a request or its health on /diagnostics (1 Hz, also while it
    # plans) has been silent this long. 6 s: six missed beats. 3 s failed a goal of a stack
    # benchmark on a 2-core machine at load average 11, the planner alive and planning (its
    # models for a newly estimated object: numpy work that holds the GIL against the beat's
    # timer). A killed planner stays in the ROS graph until DDS discovery notices (10-20 s),
    # so the beat is still what tells first.
    planner_silence_s: 6.0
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

    # --- the object model (SPEC §5: object_friction, object_mass) ---------------------------
    # The planner node whose `scenario` parameter the executor reads (to simulate executed
    # pokes) and whose object_friction and object_mass it sets before every plan request.
    planner_node: planner_node
    # Learn the object's friction and mass from every executed poke (re-simulated under a
    # grid of candidates, see poke_planner.execution.object_estimate) and plan every replan
    # with the estimate. Each goal starts from the prior: the executor cannot tell whether
    # the object was swapped between goals. The estimate and its spread are in the status
    # (friction_estimate, mass_estimate, *_std). false: the planner keeps the nominal object.
    estimate_object: true
    # The planner gets the estimate rounded to multiples of this fraction of nominal (5 %):
    # informed PokeRRT builds a data set and goal maps per object (2-3 s; the data set is cached), so
    # a lattice of values is reused from replan to replan and goal to goal instead of rebuilt
    # for every change of the estimate.
    model_step: 0.05
    estimation:
      # Candidate frictions: nominal x [0.4, 1.6] in 25 steps (5 %), wide enough for the
      # sim bridge's disturbance at 30 % sigma (draws within 2 sigma); at [0.6, 1.4] an object
      # 46 % more slippery was estimated at the bound and slid out of reach. The mass is not
      # estimated (1 step: nominal, reported with the prior's spread): a slide barely depends
      # on it (the arm strikes at a set speed), and 3 masses tripled the cost (0.6 s per poke
      # instead of 0.16 s) for estimates no better.
      friction_span: 0.6
      friction_steps: 25
      mass_span: 0.4
      mass_steps: 1
      # Prior: nominal +- 30 %, twice the sim bridge's default disturbance: a lab rarely knows
      # a friction better. At 15 % a box 25 % more slippery was still 8 % off after two S1
      # pokes (the prior held it back); at 30 %, within 5 %.
      prior_sigma: 0.3
      # How far an observed resting pose may lie from the simulated one: tracker noise at
      # both ends of the poke (2 mm, 0.01 rad each with the disturbance on) and the
      # simulator's scatter for a start known only that well. 1 cm, 0.08 rad: at 6 mm and
      # 0.05 rad the posterior collapsed onto one candidate (standard deviation 0) that was
      # 7 % off after three S1 pokes under tracker noise.
      position_sigma_m: 0.01
      yaw_sigma_rad: 0.08
      # No candidate explains a poke worse than one 5 spreads off: one poke the simulator
      # does not reproduce (the friction field, a contact grazed) can no longer rule out the
      # true friction for good. On 44 recorded robust closed-loop goals (S1-S5 and 6
      # generated tables, 4 each, full disturbance) the median error against the friction
      # the strikes met after 1, 2, 3 pokes: 0.048, 0.045, 0.038 without a floor; 0.044,
      # 0.042, 0.036 at 5. A lower floor dilutes a strong poke: at 3 (0.049, 0.040, 0.034 on
      # those goals) an S1 box 12 % slipperier and 30 % heavier, seen 7 cm past its first
      # poke's plan, was estimated at 0.195 instead of 0.165 and overshot the goal.
      outlier_sigmas: 5.0
