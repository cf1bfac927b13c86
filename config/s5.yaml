# S5: a 25 cm high wall across the table at x = 0.62 with a 20 cm wide, 8 cm high tunnel
# at y = 0. The 5 cm high box slides under the lintel; the hand, with the arm above it,
# cannot follow, so the box must be poked through. The goal (0.80, 0) is 0.70 m from
# robot 2; the last poke, from just in front of the tunnel (box centre <= ~0.615), needs a
# 12.5-24.5 cm slide. Reasoning: docs/scenario_schema.md.
name: s5
description: Divider across the table; the box must slide through a low tunnel the hand cannot enter.
table: {x: [0.15, 1.35], y: [-0.5, 0.5], friction: 1.0}
robots:
  - {name: robot1, base: [0.0, 0.0, 0.0]}
  - {name: robot2, base: [1.5, 0.0, 3.141592653589793]}
object: {size: [0.09, 0.14, 0.05], mass: 0.087, friction: 0.3, start: [0.42, 0.0, 0.0]}
goal: {position: [0.80, 0.0], tolerance: 0.06}
divider: {x: 0.62, thickness: 0.04, height: 0.25, tunnel: {center_y: 0.0, width: 0.20, height: 0.08}}
