# Impossible on purpose: the start sits in the middle of a closed cell (a 2 m cube of
# free space, [4, 6]^3) walled in by six 0.2 m thick boxes; the goal is outside.
# Start and goal are both valid points, so only a planner can find out it must fail.
name: sealed
bounds: {min: [0, 0, 0], max: [10, 10, 10]}
start: [5, 5, 5]
goal: [9, 9, 9]
clearance: 0.1
obstacles:
  # each wall spans the full outer extent [3.8, 6.2] on its two other axes
  - {type: box, min: [3.8, 3.8, 3.8], max: [4.0, 6.2, 6.2]}   # x- wall
  - {type: box, min: [6.0, 3.8, 3.8], max: [6.2, 6.2, 6.2]}   # x+ wall
  - {type: box, min: [3.8, 3.8, 3.8], max: [6.2, 4.0, 6.2]}   # y- wall
  - {type: box, min: [3.8, 6.0, 3.8], max: [6.2, 6.2, 6.2]}   # y+ wall
  - {type: box, min: [3.8, 3.8, 3.8], max: [6.2, 6.2, 4.0]}   # floor
  - {type: box, min: [3.8, 3.8, 6.0], max: [6.2, 6.2, 6.2]}   # ceiling
seed: 0
meta:
  description: >-
    Start enclosed by a closed shell of six 0.2 m boxes around a 2 m cube cell;
    goal outside. No path exists: planners must report failure, not crash.
