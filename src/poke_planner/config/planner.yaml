# Parameters of planner_node (ros2 run poke_planner planner_node --ros-args --params-file
# config/planner.yaml). Every parameter here is read once at start-up and is read-only
# afterwards: restart the node to change one. A bad value stops the node with an error naming
# it. A number parameter also takes an integer (-p time_budget_s:=30 means 30.0).
# The planner settings below are the defaults of poke_planner.planning.settings.PlannerSettings
# (but rollout_workers and robust_samples, see there), whose fields also carry each
# parameter's range (`ros2 param describe`); a test keeps the two in step.
# Not here: object_friction, object_mass, object_friction_std and object_mass_std, the object
# the planner plans for. They default to the scenario's object (the spreads to 15 % of it)
# and may be set at run time (`ros2 param set`), as executor_node does (README, ROS API).
planner_node:
  ros__parameters:
    # Scenario to plan in: 's1'..'s6' (config/s<N>.yaml, found through the installed share
    # directory or $POKE_CONFIG_DIR) or a path to a scenario file. s1 has no obstacles: the
    # quickest scenario to try the stack with.
    scenario: s1
    # 'informed_pokerrt', 'pokerrt_star' or 'pokerrt'. Informed PokeRRT (the default)
    # searches informed by a poke model: it finds plans with fewer pokes in every scenario and
    # is much faster where PokeRRT is slow (S5, S6); in S1-S4 both answer in under 2 s
    # (README, Benchmarks). PokeRRT is the paper's planner and pokerrt_star the journal's
    # PokeRRT* (choose-parent and rewiring by poke count). On its first request informed
    # PokeRRT simulates a random-poke data set and tabulates the arm's strike speeds (a few
    # seconds, cached in $POKERRT_CACHE_DIR), and for each new goal it builds a distance field
    # and a pokes-to-go map (one to two seconds, kept while the goal stays the same, as it
    # does while the executor replans). The pick-and-place baseline (pick_and_place) is
    # refused here: its plan is not pokes, which is all the node's messages carry; the table
    # benchmark runs it (README, Planners).
    planner: informed_pokerrt

    # --- sampling (SPEC §6 step 1) --------------------------------------------------------
    # Probability [0, 1] that q_rand is the goal rather than a uniform sample of the workspace:
    # the table within reach of robot 1 (arm_reach plus half the object's diagonal from its
    # base), where a poke can still act; samples beyond only drag the tree towards poses no
    # poke leaves. 0.3: most samples still explore (needed around obstacles and through S5's
    # tunnel), while about one extension in three heads straight for the goal.
    goal_bias: 0.3
    # Uniform samples of q_rand stay this far (m) inside the table edges. 0.05 m, about half
    # the object's short side: a target at the very edge only invites pokes off the table.
    sample_margin: 0.05
    # Weight (m/rad) of the yaw difference in the distance sqrt(dx^2 + dy^2 + (w dyaw)^2) used
    # to pick the nearest node. 0.2: a 90 degree turn counts like 31 cm. The box can only be
    # struck along its faces' normals, so its yaw decides where a poke can send it: in S6
    # (PokeRRT, 20 seeds) the median planning time was 18.0 s at 0.1, 10.3 s at 0.2. The goal
    # sample ignores yaw (so does the goal region).
    yaw_weight: 0.2
    # A node whose extension fails this many times in a row is no longer chosen as nearest.
    # 8: by then the node is most likely boxed in (against an obstacle, at the table edge or
    # beyond robot 1's reach), and further tries only spend simulations.
    max_extension_failures: 8
    # Processes that simulate each iteration's candidate pokes (each holds its own PyBullet
    # world; results come back in order, so plans are the same as with 1). 2 uses both cores
    # while one plan runs: 1.1-1.7x faster informed PokeRRT planning in S1-S6 (make bench-rollouts);
    # with it, make bench-planner (one trial at a time) gave informed PokeRRT medians of 0.31-0.69 s
    # in S1-S6 and 1.25 s on 50 generated scenes. A departure from PlannerSettings' defaults:
    # the library's default is 1 (simulate in the caller's process, no worker start-up),
    # right where something else needs the second core, as in the tests and the
    # multi-process benchmark.
    rollout_workers: 2

    # --- candidate pokes (SPEC §6 steps 2-4) ----------------------------------------------
    # Contour points sampled per extension before filtering. 24: after the cone and corner
    # filters a handful remain, enough to choose from without simulating dozens of pokes.
    contour_samples: 24
    # Half angle (degrees, (0, 90]) of the cone behind the object, facing away from q_rand,
    # in which contact points are kept. 35: strikes that drive the object roughly towards
    # q_rand; wider cones add pokes that mostly spin the object.
    cone_half_angle_deg: 35.0
    # Contact points closer than this (m) to a corner are dropped: 0.01 m, because a strike
    # right at a corner glances off or spins the object unpredictably.
    corner_margin: 0.01
    # Distance (m) of the striking point outside the contour, where the strike starts. 0.03 m:
    # room for the end effector to get up to speed before contact, while staying close enough
    # to strike an object standing near an obstacle.
    d_extend: 0.03
    # End-effector strike speeds (m/s). [0.3, 1.0] is the journal's range (SPEC §6 step 4);
    # a speed the arm cannot reach at a contact point is never tried there.
    speed_min: 0.3
    speed_max: 1.0
    # Speeds tried per kept contact point; the first is the fastest feasible one, the others
    # are drawn uniformly below it. 3: a long, a medium and a short poke from each point.
    speeds_per_point: 3
    # Planned strikes stay this fraction below the fastest feasible speed (0.05 = 5 %): the
    # executor re-anchors each poke to where the object really rests, a centimetre or two off
    # the plan, and a strike planned at the limit would then exceed it and be refused.
    speed_margin: 0.05
    # Reach of robot 1 (m) from its base; starts farther away are refused as INVALID_START.
    # 0.85 m: the Franka Panda's reach.
    arm_reach: 0.85
    # Farthest one poke slides the object (m); goals beyond reach + this are refused as
    # INVALID_GOAL instead of searching for the whole time budget. 0.25 m: above the
    # longest random-poke slides of the scenario objects (about 0.2 m).
    max_slide: 0.25
    # The object's footprint is grown by this (m) when tested against obstacles. 0.005 m:
    # a margin for the simulator's contact tolerance, small enough for S5's tunnel.
    obstacle_clearance: 0.005

    # --- goal and termination --------------------------------------------------------------
    # Goal region radius (m) when a request's tolerance is <= 0. 0.05 m: the scenarios'
    # goal tolerance and the executor's replanning threshold (SPEC §6: 5 cm).
    goal_tolerance: 0.05
    # Wall-clock budget (s) per request; TIMEOUT when spent. 240 s: the paper's trial limit,
    # so results compare with SPEC §8. Lower it for interactive use.
    time_budget_s: 240.0
    # Node limit of the planning graph per request; NO_PLAN when reached. 5000: far above
    # what a successful search needs, it only bounds memory and nearest-neighbour time.
    max_nodes: 5000
    # Seed of the random generator. Every request uses exactly this seed, so the same request
    # to the same node gives the same plan; change it to get another plan.
    seed: 0

    # --- robustness to the object model (the executor's estimate and its spread) -----------
    # Object samples (friction, mass) drawn from object_friction_std and object_mass_std
    # around object_friction and object_mass (run-time parameters, set by the executor to its
    # estimate) under which a plan's last poke must land in the goal region, and a poke that
    # leaves the object near the edge of robot 1's reach must keep it within reach (or in
    # the goal): the plan holds for the object as it may really be. 0 plans for the nominal
    # object only (the library's default, and the planner benchmark's: its plans are replayed
    # in the nominal world). 8: a departure from PlannerSettings' default, the node faces a
    # real object (README, Benchmarks, for what it costs).
    # When no plan passes the checks (the object near the edge of the reach, say), the
    # planner plans for the nominal object instead and says so (`nominal_fallback` in its
    # status, predicted_success below robust_fraction): a poke the executor learns from beats
    # giving up.
    robust_samples: 8
    # Fraction of the samples in which the last poke must land in the goal region.
    robust_fraction: 0.9
    # The checks simulate the samples lowest and highest friction first and stop once the
    # verdict is sure (at 0.9 of 8, one miss decides). true: a reach (dead-end) check that
    # needs every sample passes once those two do, since a slide's length follows the
    # friction (the two gave the verdict of all eight in 386 of 388 checks, S1 and three
    # generated scenes); the goal check always stays exact. false: all samples, exactly.
    robust_bracket: true
    # ... and land this far (m) inside it, for what the samples leave out (tracker noise,
    # the friction field, the estimate's own error). Without it, plans aim at the goal's
    # edge: S1's last pokes landed 4.8 cm from the goal's centre (tolerance 5 cm), and in a
    # disturbed stack run 6 of 40 robust S1/S2 goals ended 0.050-0.063 m from it, beyond
    # the reach, where no poke can act. With 1 cm: 2.3 cm (S1), 2.8 cm (S2, S6), for 40-80 %
    # more planning time in S1 and S2 (README, Benchmarks). A departure from the library
    # default (0), like robust_samples.
    robust_goal_margin: 0.01
    # A plan's last poke that comes after other pokes is checked under at most this relative
    # spread (5 %), not today's: the executor learns the object from the earlier pokes (its
    # friction estimate was within 1-3 % after two S1 pokes in 6 of 8 noisy trials). Under
    # the prior's +-30 % no last poke into S6's goal, beyond the reach, would pass.
    robust_learnt_spread: 0.05
    # Longest search (s) for a plan that passes those checks; the rest of the budget then
    # plans for the nominal object (nominal_fallback: the executor learns the object from the
    # pokes and replans). The robust search's time has a heavy tail: S6 from 12 starts within
    # 3 mm and 0.025 rad of its start (seed 0) took 3.1-20.4 s in 9 and over 60 s in 3,
    # where the nominal search took 1.1-6.8 s from all 12. 20 s: past every robust success
    # of that sample, far short of the 240 s budget.
    robust_time_s: 20.0

    # --- pokerrt_star and informed_pokerrt -----------------------------------------------------
    # Random pokes simulated for the displacement data set (rewiring radius and delta-q
    # proposals), each struck across robot 1's reach on an empty table so that every speed of
    # the range is feasible. 300: about 240 usable pokes (the rest are too close to a corner
    # or tip the object), a stable mean displacement, in about two seconds of simulation.
    dataset_size: 300
    # Pokes at speed_max added to the data set (uniform contour points): the longest slides,
    # which cross a tunnel or pass an obstacle in one go and which uniform speeds rarely
    # sample. 60 (a fifth of the set): S5, 4 seeds, 4 pokes in a median 0.6 s instead of 5
    # pokes in 5 s; 26 generated scenes, 3.65 instead of 3.77 mean pokes for 0.2 s more
    # planning (the maps grow with the set); S6 slower, 2.3 s instead of 1.2 s median.
    # The mean displacement r (rewiring, nearest) stays that of the random pokes.
    fastest_pokes: 60

    # --- pokerrt_star only ----------------------------------------------------------------------
    # A re-simulated data-set poke replaces a node's incoming edge (choose-parent, rewiring)
    # only if it lands within this distance (m) of the node's position, at any yaw.
    # 0.02: within the tracker's noise and far inside the executor's 5 cm replanning threshold.
    reconnect_tolerance: 0.02
    # Neighbours within r re-simulated per new node, for choose-parent (fewest pokes first)
    # and again for rewiring (most pokes first): each costs one simulated poke.
    reconnect_candidates: 4

    # --- informed_pokerrt only ------------------------------------------------------------------
    # Data-set predictions re-simulated per extension: those landing closest to q_rand, or
    # for the goal sample those with the fewest predicted pokes to go. 12: a few well-aimed
    # proposals cost less than the cone-filtered candidates they replace. Against 8 in
    # make bench-planner (20 trials): S3 4.95 pokes instead of 5.05, other scenarios within
    # 0.05 pokes, for 0.1-1.0 s more median planning.
    delta_q_proposals: 12
    # A goal-expansion poke that stops within 2 goal tolerances of the goal's centre without
    # reaching the goal is aimed again, up to this many times: its offset on the face and its
    # speed corrected by a local model of the data set's pokes (models/poke_aim.py).
    # Against 0 (planner_benchmark, 10 seeds per scenario, 30 generated, nominal object, the
    # two runs side by side): S6 10/10 in a median 6.7 s instead of 9/10 in 19.5 s (0.37x the
    # time, paired); S1-S4 and the generated tables within 6 % (the same 25/30), S5 1.3x
    # (0.8 -> 1.1 s). Where the arm is slow (S6 from 0.78-0.83 m) most misses are short ones
    # that want more speed than the arm has: aiming cannot help those.
    aim_attempts: 2
    # informed PokeRRT's goal bias. Its goal samples run the informed best-first expansion (the data
    # set's predictions, the strike speed map and the pokes-to-go map pick what to simulate),
    # its main engine; uniform samples only keep it exploring. 0.5: in S5 (10 trials each) a
    # median of 3.5 s against 5.9 s at 0.3, with 5.0 against 5.1 pokes.
    informed_goal_bias: 0.5
    # (refine_time_s and refine_time_fraction also bound pokerrt_star's growth after its first
    # plan.) Longest time (s) spent after the first solution looking for plans with fewer pokes. The
    # refinement stops sooner once the plan has no more pokes than the pokes-to-go map
    # predicts from the start (OMPL's cost threshold, in pokes), and after
    # refine_time_fraction of the search's time to its first plan. 2.0 s caps it where the
    # first plan took long (it once took S5 from 6 to 5 pokes 0.6 s in).
    refine_time_s: 2.0
    # The refinement also stops after this fraction of the time the search took to find its
    # first plan. 0.5: over S1-S6 (4 seeds) and 30 generated scenes the informed search's
    # first plan was its best in all but one case (S5, 6 -> 5 pokes, 0.6 s into a 2 s
    # refinement after a 3.8 s search), so a plan found in 0.3 s is returned 0.15 s later,
    # not 2 s later.
    refine_time_fraction: 0.5
    # informed PokeRRT's goal bias while refining. 0.9: the refinement is a search for shorter ways
    # to the goal, which the best-first goal expansion finds; in S6 (20 trials, 3 s of
    # refinement) 5.05 pokes against 5.20 at informed_goal_bias's 0.5.
    refine_goal_bias: 0.9
    # Rewiring radius as a fraction of the mean random-poke displacement: of two nodes that
    # close the one needing more pokes is pruned. 0.2 (about 2 cm): against 0.25 in S6
    # (20 trials) a median of 1.3 s and 5.00 pokes instead of 5.5 s and 5.05, because the
    # launch band from which a strike reaches S6's goal is narrow and pruning 2.5 cm around
    # a node removed poses that could get there; S5 plans more slowly (8.9 s against 6.7 s).
    # The whole stack under disturbance succeeded in S6 in 1 of 5 trials at 0.2 and 3 of 5
    # at 0.25: too few trials to tell apart, but worth watching (README, Benchmarks).
    rewire_radius_fraction: 0.2
    # Weight (m/rad) of the yaw difference, taken modulo a half turn (a box turned by pi is
    # the same box), in the rewiring distance; 0 prunes by position alone. Measured back to
    # back (make bench-planner, 20 trials per S-cell, random:50 seed 0, 60 s, 2 rollout
    # workers): at 0.1 (a 2 cm radius then spans about 11 degrees) informed PokeRRT crossed the
    # dividers of random0-030 and 045, which it never crossed at 0, but lost 013 and 018
    # (44/50 either way, median 1.29 s against 1.25 s), and S6 went from 0.69 s and 4.05
    # pokes to 0.97 s and 5.00 pokes. No gain on the tables nobody tuned for: 0 stays.
    rewire_yaw_weight: 0.0
    # ... but a search that fills max_nodes without a plan (how 030 and 045 failed at 0,
    # after about 36 s) starts over with this weight for the time left. 0.1: the weight that
    # crossed those dividers. Equal to rewire_yaw_weight: no second search.
    retry_rewire_yaw_weight: 0.1
    # A search can end with no node left to extend (each retired after
    # max_extension_failures, or pruned by a better one) while time remains and no plan was
    # found, as S6 replans did after 3 to 58 s: it then starts over with a new tree from the
    # generator's next draws, up to this many times (random restarts cut a search time's
    # heavy tail). Not when nothing grew from the start: that start is answered at once.
    # 0: such a search ends with NO_PLAN. 2: S6, 20 disturbed closed-loop trials, 8/20 against
    # 6/20 at 0; 20 generated tables 14/20 both (README, Benchmarks).
    dead_tree_restarts: 2
    # A search that has run this long (s) without a plan starts over with a new tree (the
    # generator's next draws), each new one allowed twice as long as the one before: random
    # restarts against the search time's heavy tail, which a dead tree is only one case of.
    # Of 95 disturbed S6 first plans, 89 took 13-55 s and 6 took 126-217 s; tunnel tables'
    # first plans varied 12-137 s from one run to the next. 40 s: past most searches that
    # find a plan. S6, 20 disturbed closed-loop trials, 10/20 against 9/20 at 0; 40
    # generated tables 31/40 both, first plan 1.00-1.02x (README, Benchmarks). Wall-clock,
    # like robust_time_s: a search that runs this long depends on the machine's speed as well
    # as on the seed (one that finds its plan sooner does not). 0: a search runs until a
    # plan or the budget.
    restart_after_s: 40.0
    # Share of the strike directions the arm must be able to make (at speed_min or faster,
    # from the strike speed map) at a distance from robot 1's base for it to count as within
    # the poking reach: the reach the robustness checks keep the object within (dead ends).
    # 0.75: 0.795 m for the scenarios' boxes (0.815 m at 0.6, where 69 % of the directions
    # are feasible; 0.835 m at 0.5).
    reach_directions: 0.75
