# S3: four 8 x 8 x 10 cm obstacles. A row of three at x = 0.58 (y = -0.28, 0.02, 0.32)
# leaves two 0.22 m gaps; a fourth at (0.78, -0.10), below the goal, narrows the way out of
# the lower gap to about 0.13 m, so the upper gap is the clear corridor.
# Reasoning: docs/scenario_schema.md.
name: s3
description: Four fixed obstacles; the clear corridor to the goal runs through the upper gap.
table: {x: [0.15, 1.35], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.5, 0.0, 3.141592653589793]}
object: {size: [0.09, 0.14, 0.05], mass: 0.087, friction: 0.3, start: [0.40, -0.05, 0.0]}
goal: {position: [0.80, 0.10], tolerance: 0.05}
obstacles:
  - {center: [0.58, 0.02], size: [0.08, 0.08, 0.10]}    # on the start-goal line
  - {center: [0.58, 0.32], size: [0.08, 0.08, 0.10]}    # 0.22 m gap above the first
  - {center: [0.58, -0.28], size: [0.08, 0.08, 0.10]}   # 0.22 m gap below the first
  - {center: [0.78, -0.10], size: [0.08, 0.08, 0.10]}   # below the goal region
