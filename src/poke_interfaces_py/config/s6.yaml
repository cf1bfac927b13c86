# S6: robot 2 moved to x = 1.70 so the two reachable regions do not overlap (robot 1 up to
# about 0.80 m, robot 2 from about x = 0.90 on the centre line). The goal is 0.95 m from
# robot 1 and 0.75 m from robot 2, its region's near edge 0.89 m out, beyond the 0.87-0.88 m
# that a push of robot 1 reaches with the box's centre: only a poke gets the box there.
# Reasoning: docs/scenario_schema.md.
name: s6
description: Non-overlapping reachable regions; the goal region is beyond robot 1's reach.
table: {x: [0.15, 1.55], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.70, 0.0, 3.141592653589793]}
object: {size: [0.09, 0.14, 0.05], mass: 0.087, friction: 0.3, start: [0.50, 0.0, 0.0]}
goal: {position: [0.95, 0.0], tolerance: 0.06}
