# depot: Nav2's depot map (config/maps) with 10 moving boxes and walkers, 0.1 s per frame.
# Written by sepso_sim.map_scene.make_map_scenario('depot', 10, seed=0).
scenario:
  name: depot
  frame_dt: 0.1
  occupancy_map: depot
  map: {xmin: 0.0, ymin: 0.0, xmax: 30.200000000000003, ymax: 15.350000000000001}
  search_bounds: {xmin: 0.0, ymin: 0.0, xmax: 30.200000000000003, ymax: 15.350000000000001}
  obstacle_limits: {xmin: 0.0, ymin: 0.0, xmax: 30.200000000000003, ymax: 15.350000000000001}
  start: {position: [7.675, 5.825], velocity: [0.0, 0.0]}
  goal: {position: [27.325, 1.275], velocity: [0.0, 0.0]}
  obstacles:
    - {id: box_0, static: false, velocity: [0.326, -0.199], polygon: [[5.882, 2.991], [6.059, 3.382], [5.668, 3.559], [5.491, 3.168]]}
    - {id: box_2, static: false, velocity: [0.41, 0.088], polygon: [[13.728, 6.863], [14.137, 6.978], [14.022, 7.387], [13.613, 7.272]]}
    - {id: box_4, static: false, velocity: [0.285, 0.282], polygon: [[10.763, 6.901], [11.049, 7.363], [10.587, 7.649], [10.301, 7.187]]}
    - {id: box_6, static: false, velocity: [-0.238, -0.33], polygon: [[18.139, 6.586], [18.714, 6.989], [18.311, 7.564], [17.736, 7.161]]}
    - {id: box_8, static: false, velocity: [0.369, -0.307], polygon: [[5.045, 7.972], [5.478, 8.245], [5.205, 8.678], [4.772, 8.405]]}
  discs:
    - {id: walker_1, static: false, velocity: [0.408, -0.176], center: [6.925, 12.375], radius: 0.304}
    - {id: walker_3, static: false, velocity: [-0.28, -0.075], center: [27.775, 12.925], radius: 0.336}
    - {id: walker_5, static: false, velocity: [-0.372, 0.333], center: [9.575, 1.175], radius: 0.312}
    - {id: walker_7, static: false, velocity: [-0.064, -0.352], center: [1.225, 10.575], radius: 0.264}
    - {id: walker_9, static: false, velocity: [-0.25, -0.168], center: [3.375, 4.825], radius: 0.307}
