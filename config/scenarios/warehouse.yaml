# warehouse: Nav2's warehouse map (config/maps) with 20 moving boxes and walkers, 0.1 s per frame.
# Written by sepso_sim.map_scene.make_map_scenario('warehouse', 20, seed=0).
scenario:
  name: warehouse
  frame_dt: 0.1
  occupancy_map: warehouse
  map: {xmin: -15.1, ymin: -25.0, xmax: 15.08, ymax: 25.22}
  search_bounds: {xmin: -15.1, ymin: -25.0, xmax: 15.08, ymax: 25.22}
  obstacle_limits: {xmin: -15.1, ymin: -25.0, xmax: 15.08, ymax: 25.22}
  start: {position: [13.085, 16.745], velocity: [0.0, 0.0]}
  goal: {position: [-4.375, 5.825], velocity: [0.0, 0.0]}
  obstacles:
    - {id: box_0, static: false, velocity: [0.442, 0.046], polygon: [[-12.081, -8.887], [-12.013, -8.391], [-12.509, -8.323], [-12.577, -8.819]]}
    - {id: box_2, static: false, velocity: [0.457, 0.008], polygon: [[-5.631, -10.467], [-4.943, -10.431], [-4.979, -9.743], [-5.667, -9.779]]}
    - {id: box_4, static: false, velocity: [-0.184, 0.097], polygon: [[2.478, -21.274], [3.044, -21.162], [2.932, -20.596], [2.366, -20.708]]}
    - {id: box_6, static: false, velocity: [0.403, -0.049], polygon: [[10.863, -1.591], [11.141, -1.137], [10.687, -0.859], [10.409, -1.313]]}
    - {id: box_8, static: false, velocity: [-0.128, 0.321], polygon: [[-12.1, 15.931], [-11.991, 16.55], [-12.61, 16.659], [-12.719, 16.04]]}
    - {id: box_10, static: false, velocity: [-0.167, 0.27], polygon: [[4.385, 11.107], [4.473, 11.615], [3.965, 11.703], [3.877, 11.195]]}
    - {id: box_12, static: false, velocity: [0.031, 0.462], polygon: [[12.007, -3.954], [12.664, -3.893], [12.603, -3.236], [11.946, -3.297]]}
    - {id: box_14, static: false, velocity: [0.304, 0.103], polygon: [[-0.714, 10.456], [-0.096, 10.656], [-0.296, 11.274], [-0.914, 11.074]]}
    - {id: box_16, static: false, velocity: [0.289, -0.11], polygon: [[1.433, 19.811], [2.039, 19.913], [1.937, 20.519], [1.331, 20.417]]}
    - {id: box_18, static: false, velocity: [-0.344, 0.175], polygon: [[4.189, -14.745], [4.195, -14.051], [3.501, -14.045], [3.495, -14.739]]}
  discs:
    - {id: walker_1, static: false, velocity: [-0.047, -0.36], center: [4.865, -22.975], radius: 0.311}
    - {id: walker_3, static: false, velocity: [0.207, 0.41], center: [-13.405, 15.245], radius: 0.323}
    - {id: walker_5, static: false, velocity: [-0.232, -0.307], center: [1.115, -9.055], radius: 0.317}
    - {id: walker_7, static: false, velocity: [-0.184, 0.155], center: [11.375, 24.485], radius: 0.319}
    - {id: walker_9, static: false, velocity: [-0.233, 0.289], center: [4.145, 1.205], radius: 0.343}
    - {id: walker_11, static: false, velocity: [-0.161, -0.157], center: [-5.545, 3.665], radius: 0.273}
    - {id: walker_13, static: false, velocity: [0.196, 0.271], center: [-1.615, 14.075], radius: 0.284}
    - {id: walker_15, static: false, velocity: [-0.253, -0.14], center: [-6.205, -12.715], radius: 0.259}
    - {id: walker_17, static: false, velocity: [0.298, -0.147], center: [-5.845, -14.335], radius: 0.313}
    - {id: walker_19, static: false, velocity: [-0.414, 0.106], center: [5.225, 0.275], radius: 0.345}
