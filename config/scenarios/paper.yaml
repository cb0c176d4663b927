# The paper's dynamic map (Xin et al., SEPSO, Fig. PP): 3.66 m square, 6 moving
# and 2 static quadrilaterals (obstacle 0 is non-convex). Frame 0 as in the
# authors' published code (seed 2), converted from cm to metres; one paper frame
# is one second of this motion (cm per frame -> m/s with frame_dt = 1 s).
scenario:
  name: paper
  frame_dt: 1.0
  map: {xmin: 0.0, ymin: 0.0, xmax: 3.66, ymax: 3.66}
  # start, goal and waypoints stay in here (the paper's search range, 5..360 cm)
  search_bounds: {xmin: 0.05, ymin: 0.05, xmax: 3.60, ymax: 3.60}
  # a moving obstacle's velocity component flips when any vertex leaves these
  obstacle_limits: {xmin: 0.46, ymin: 0.0, xmax: 3.20, ymax: 3.66}
  start: {position: [0.20, 0.20], velocity: [0.0, -0.03]}
  goal: {position: [3.50, 3.50], velocity: [0.0, 0.08]}
  obstacles:
    - {id: dyn_0, static: false, velocity: [0.03, 0.02], polygon: [[1.6, 1.42], [1.44, 1.98], [2.39, 1.69], [1.91, 1.59]]}
    - {id: dyn_1, static: false, velocity: [-0.04, -0.01], polygon: [[0.79, 2.42], [1.26, 2.51], [0.85, 2.9], [0.6, 2.71]]}
    - {id: dyn_2, static: false, velocity: [0.03, 0.04], polygon: [[2.3, 2.21], [2.09, 2.71], [2.38, 2.76], [2.53, 2.43]]}
    - {id: dyn_3, static: false, velocity: [-0.03, 0.0], polygon: [[1.73, 0.46], [1.77, 1.09], [2.33, 1.13], [2.57, 0.34]]}
    - {id: dyn_4, static: false, velocity: [-0.05, -0.04], polygon: [[2.48, 1.57], [2.21, 2.06], [2.51, 2.12], [2.72, 1.89]]}
    - {id: dyn_5, static: false, velocity: [-0.05, -0.04], polygon: [[1.6, 2.85], [1.2, 3.36], [2.04, 3.41], [2.18, 3.02]]}
    - {id: sta_6, static: true, velocity: [0.0, 0.0], polygon: [[2.78, 3.09], [2.78, 3.35], [3.16, 3.36], [3.14, 3.0]]}
    - {id: sta_7, static: true, velocity: [0.0, 0.0], polygon: [[0.8, 0.59], [0.76, 1.78], [0.93, 1.78], [0.97, 0.62]]}
