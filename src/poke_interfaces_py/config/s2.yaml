# S2: S1 plus two 8 x 8 x 10 cm obstacles in a row at x = 0.60. Obstacle A sits on the
# straight start-goal line; the gap between A and B is 0.22 m and the side above A 0.43 m,
# both wider than the box's 0.166 m diagonal. Reasoning: docs/scenario_schema.md.
name: s2
description: Two fixed obstacles between the start and the goal region.
table: {x: [0.15, 1.35], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.5, 0.0, 3.141592653589793]}
object: {size: [0.09, 0.14, 0.05], mass: 0.087, friction: 0.3, start: [0.40, -0.05, 0.0]}
goal: {position: [0.80, 0.10], tolerance: 0.05}
obstacles:
  - {center: [0.60, 0.03], size: [0.08, 0.08, 0.10]}    # A: on the start-goal line
  - {center: [0.60, -0.27], size: [0.08, 0.08, 0.10]}   # B: 0.22 m below A
