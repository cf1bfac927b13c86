# S5: a divider along x at y = 0 with a tunnel at x in [0.40, 0.60], 8 cm high under a
# 15 cm wall (a 25 cm wall met the elbow when striking beside it). The 5 cm box fits under the lintel (9 cm wide at yaw 0, 14 cm at yaw pi/2,
# both < 20 cm); the hand, with the arm above it, cannot follow. Crossing the wall is a
# poke along +y, tangential for robot 1, where the Panda's joint limits allow up to about
# 1 m/s (radial strikes top out near 0.6 m/s). Start 0.56 m from robot 1; goal 0.77 m from
# robot 1 and 0.78 m from robot 2. Reasoning: docs/scenario_schema.md.
name: s5
description: A divider runs across the table from robot 1 towards robot 2; the box must slide through a low tunnel the hand cannot enter.
table: {x: [0.15, 1.35], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.40, 0.0, 3.141592653589793]}
object: {size: [0.09, 0.14, 0.05], mass: 0.087, friction: 0.3, start: [0.50, -0.24, 0.0]}
goal: {position: [0.66, 0.22], tolerance: 0.06}
divider:
  {along: x, at: 0.0, thickness: 0.04, height: 0.15, tunnel: {center: 0.50, width: 0.20, height: 0.08}}
