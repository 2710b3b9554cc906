# The smallest fleet problem: two UAVs whose straight lines cross at the same time.
# A flies west -> east, B south -> north, both at 5 m height; each is 9 m from the
# crossing point [10, 10, 5], so at equal speed they arrive together. No obstacles:
# only the separation keeps them apart.
name: crossing
bounds: {min: [0, 0, 0], max: [20, 20, 10]}
clearance: 0.2
obstacles: []
uavs:
  - {start: [1, 10, 5], goal: [19, 10, 5]}    # A: west -> east
  - {start: [10, 1, 5], goal: [10, 19, 5]}    # B: south -> north
separation: {d_min: 1.5, d_max: 6.0}
seed: 0
meta:
  description: >-
    Two UAVs on crossing straight lines that reach the crossing point [10, 10, 5]
    at the same time; no obstacles.
