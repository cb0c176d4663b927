# Non-convex: L- and U-shaped static obstacles, the traps that pull a swarm into a local minimum,
# plus four slowly moving convex obstacles (<= 0.08 m/s). 6 m square map; the start (0.5, 3.0) and
# goal (5.5, 3.0) stand still and are free at frame 0. The straight line from start to goal runs into
# the mouth of u_trap, a U opening towards the start, so a path must go around it; l_* and u_low
# narrow the detours. Obstacles do not overlap at frame 0; moving ones bounce off the map edges.
# Metres and m/s; frame_dt = 1 s of motion per frame. Drawn by hand.
scenario:
  name: nonconvex
  frame_dt: 1.0
  map: {xmin: 0.0, ymin: 0.0, xmax: 6.0, ymax: 6.0}
  search_bounds: {xmin: 0.1, ymin: 0.1, xmax: 5.9, ymax: 5.9}
  obstacle_limits: {xmin: 0.0, ymin: 0.0, xmax: 6.0, ymax: 6.0}
  start: {position: [0.5, 3.0], velocity: [0.0, 0.0]}
  goal: {position: [5.5, 3.0], velocity: [0.0, 0.0]}
  obstacles:
    # U opening west, towards the start: arms y 2.0-2.3 and 3.7-4.0, base x 3.4-3.7
    - {id: u_trap, static: true, velocity: [0.0, 0.0], polygon: [[2.3, 2.0], [3.7, 2.0], [3.7, 4.0], [2.3, 4.0], [2.3, 3.7], [3.4, 3.7], [3.4, 2.3], [2.3, 2.3]]}
    # U opening north, below the trap
    - {id: u_low, static: true, velocity: [0.0, 0.0], polygon: [[1.8, 0.6], [3.0, 0.6], [3.0, 1.6], [2.7, 1.6], [2.7, 0.9], [2.1, 0.9], [2.1, 1.6], [1.8, 1.6]]}
    # L in the upper left
    - {id: l_upper, static: true, velocity: [0.0, 0.0], polygon: [[0.8, 4.2], [1.1, 4.2], [1.1, 5.0], [2.0, 5.0], [2.0, 5.3], [0.8, 5.3]]}
    # L in the lower right
    - {id: l_lower, static: true, velocity: [0.0, 0.0], polygon: [[4.2, 0.8], [5.3, 0.8], [5.3, 2.0], [5.0, 2.0], [5.0, 1.1], [4.2, 1.1]]}
    # L shielding the goal from above
    - {id: l_goal, static: true, velocity: [0.0, 0.0], polygon: [[4.3, 3.6], [4.6, 3.6], [4.6, 4.5], [5.6, 4.5], [5.6, 4.8], [4.3, 4.8]]}
    - {id: dyn_0, static: false, velocity: [0.05, 0.0], polygon: [[1.2, 2.0], [1.5, 2.0], [1.5, 2.3], [1.2, 2.3]]}
    - {id: dyn_1, static: false, velocity: [0.0, -0.06], polygon: [[4.0, 2.6], [4.3, 2.4], [4.4, 2.8], [4.1, 3.0]]}
    - {id: dyn_2, static: false, velocity: [-0.04, 0.05], polygon: [[3.0, 5.0], [3.5, 5.1], [3.2, 5.4]]}
    - {id: dyn_3, static: false, velocity: [0.08, 0.03], polygon: [[0.6, 0.6], [1.0, 0.6], [1.1, 0.9], [0.8, 1.1], [0.5, 0.9]]}
