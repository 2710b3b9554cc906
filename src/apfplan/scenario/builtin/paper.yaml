# Reconstruction of the paper's simulation: a 10 m room with seven obstacles.
# Obstacle 0 sits exactly on the straight start-goal line: there attraction and
# repulsion cancel and traditional APF stalls (the local-minimum trap). The other six
# keep their surfaces >= 2 m from that line and >= 5 m from start and goal, and >= 1.5 m
# from the central sphere, so e.g. start -> [4.1, 4.1, 6.8] -> goal is free by > 1 m.
name: paper
bounds: {min: [0, 0, 0], max: [10, 10, 10]}
start: [1, 1, 1]
goal: [9, 9, 9]
clearance: 0.1
obstacles:
  - {type: sphere, center: [5, 5, 5], radius: 1.0}               # the trap, on the line
  - {type: box, min: [1, 6, 0], max: [2, 7, 4]}                  # pillar
  - {type: cylinder, center: [7, 2], radius: 0.5, z_min: 0, z_max: 6}  # post
  - {type: box, min: [6, 6, 0], max: [8, 8, 2]}                  # table block on the floor
  - {type: sphere, center: [2, 7, 7], radius: 0.8}               # hanging lamp
  - {type: cylinder, center: [3, 8], radius: 0.6, z_min: 0, z_max: 10}  # floor-to-ceiling column
  - {type: box, min: [7.5, 3.5, 2], max: [9, 4.5, 6]}            # shelf
seed: 0
planner: {k_att: 5, k_rep: 3, rho0: 0.5}
meta:
  description: >-
    Paper simulation: 10 m cube, start [1,1,1], goal [9,9,9], seven mixed obstacles,
    one sphere centred exactly on the start-goal line where traditional APF stalls.
