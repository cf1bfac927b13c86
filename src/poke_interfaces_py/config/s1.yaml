# S1: no obstacles. Distances: start 0.40 m from robot 1; goal 0.71 m from robot 2 and
# 0.43 m from the start (about 2-10 pokes of 4-21 cm). Reasoning: docs/scenario_schema.md.
name: s1
description: No obstacles. Robot 1 pokes the box from its side of the table into robot 2's reach.
table: {x: [0.15, 1.35], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.5, 0.0, 3.141592653589793]}
object: {size: [0.09, 0.14, 0.05], mass: 0.087, friction: 0.3, start: [0.40, -0.05, 0.0]}
goal: {position: [0.80, 0.10], tolerance: 0.05}
