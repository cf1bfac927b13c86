# S4: S1 with the wide object: its smaller horizontal side (0.11 m) is wider than the
# 0.10 m gripper opening, so it cannot be grasped. Reasoning: docs/scenario_schema.md.
name: s4
description: Wide object (11 x 18 x 11 cm) that the 10 cm gripper cannot grasp; no obstacles.
table: {x: [0.15, 1.35], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.5, 0.0, 3.141592653589793]}
object: {size: [0.11, 0.18, 0.11], mass: 0.112, friction: 0.3, start: [0.40, -0.05, 0.0]}
goal: {position: [0.80, 0.10], tolerance: 0.05}
