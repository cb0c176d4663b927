# The paper's robot and scene model, on top of config/planner.yaml (load both, this one second):
#   ros2 run sepso_planner planner --ros-args --params-file .../planner.yaml --params-file .../paper.yaml
# A point robot (no clearance) and no prediction of moving obstacles, as the paper plans. The swarm is
# the paper's in planner.yaml already (Table hyper8path, G = 8, N = 170, W = 8, alpha, beta, gamma, TW,
# delta). This package's additions stay on: the polish and the 15 ms time budget; for the paper's raw
# planner also set shortcut: false and time_budget_s: 0.0. The demo, graph_latency and robustness
# benchmarks, which run the paper's scene, use this file.
planner:
  ros__parameters:
    robot_radius: 0.0
    prediction_horizon_s: 0.0
    prediction_spread: 0.0
    prediction_near_s: 0.0
    prediction_turn_speed: 0.0
