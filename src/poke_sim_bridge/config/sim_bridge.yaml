# Parameters of sim_bridge_node, the hardware stand-in (poke_sim_bridge/sim_bridge_node.py).
# All are read once at start-up (read-only). Installed to share/poke_sim_bridge/config/;
# use: sim_bridge_node --ros-args --params-file <that file> [-p name:=value ...]
sim_bridge_node:
  ros__parameters:
    # Scenario name (s1..s6, looked up in the installed config/) or path of a scenario file.
    scenario: s1
    # Simulated seconds per wall-clock second while a strike runs: 1.0 paces strikes like the
    # hardware, larger is faster, 0.0 runs as fast as possible.
    real_time_factor: 1.0
    # Rate (Hz) of /poke/object_pose, /poke_sim/object_marker and /joint_states, busy or
    # idle, in simulated time (at real_time_factor 0 a strike's poses come faster than that on
    # the wall, at the rate per simulated second); at least 30.
    pose_rate_hz: 50.0
    # Robot 1's reach (m) drawn in /poke_sim/scene: keep it the planner's arm_reach
    # (planner.yaml), the reach the planner plans with.
    arm_reach: 0.85
    # Show the PyBullet GUI (needs a display).
    gui: false
    # The sim-to-real gap: object friction and mass drawn once per run (start and every
    # /poke_sim/reset) around the scenario's values, and noise on every tracked pose.
    disturbance:
      enabled: false
      seed: 0
      friction_sigma: 0.15   # relative standard deviation (0.15 = 15 %)
      mass_sigma: 0.15       # relative standard deviation
      pose_noise_m: 0.002    # standard deviation of tracked x and y (m)
      pose_noise_rad: 0.01   # standard deviation of tracked yaw (rad)
      # A known offset of the object from the scenario: friction and mass are nominal x these
      # before any draw, also with the disturbance off (0.75: a table 25 % more slippery).
      friction_scale: 1.0
      mass_scale: 1.0
