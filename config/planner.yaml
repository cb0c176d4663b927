# Parameters of the planner node (ros2 run sepso_planner planner --ros-args --params-file config/planner.yaml).
# Units are SI (metres, seconds). The defaults here equal the node's declared defaults; a test keeps them in step.
# They are a robot's: clearance and prediction on. config/paper.yaml, loaded after this file, gives the paper's.
planner:
  ros__parameters:
    # (compiled) marks what is compiled into the engines: a change builds new ones on a worker
    # thread while the old ones plan; everything else applies to the engines in use at once.
    groups: 8                 # (compiled) G, one hyper-parameter row each
    particles: 170            # (compiled) N per group
    waypoints: 8              # (compiled) W free waypoints between start and goal
    device: auto              # (compiled) auto = CUDA when present, else CPU
    compile: true             # (compiled) compile the engines (AOTInductor packages) at start-up, then fast plans
    prebuilt_engines: true    # rebuilds compile in a child process, stored for next time (loaded at start-up)
    engine_store_dir: ""      # empty: ~/.cache/sepso_planner/engines ($XDG_CACHE_HOME)
    edge_capacities: [32, 256, 1024]  # (compiled) at start-up, ready after the first; paper 32, crowded 256, large 1024 edges
    max_edges: 1024           # a scene with more obstacle edges gets TOO_MANY_EDGES, not a plan
    hyperparams_file: ''      # '' = paper_sepso_path (Table hyper8path); a shipped set name or a YAML path
    torch_threads: 1          # 0 = torch's default; 1 holds up best when cores are shared
    seed: 0                   # a change reseeds (and forgets the previous path)
    # iterations, PI and AT
    max_iterations: 0         # 0 = 50 with AT, 30 without
    use_pi: true
    gamma: 0.25               # PI: fraction of each group seeded around the previous path
    pi_interval: 0.5          # PI: seed half-width, fraction of range / (W + 1)
    use_at: true
    truncation_window: 20     # AT: TW
    delta: 0.1                # AT: std of the best fitness, metres
    min_iterations: 5
    time_budget_s: 0.015      # deadline: with a free path known, a plan ends within 15 ms (the paper's 67 plans/s), polish included; 0 = off: AT only
    max_plan_time_s: 0.1      # without a free path after this long, answer NO_COLLISION_FREE_PATH (a hard frame cannot stall the node); 0 = off
    # fitness = length + alpha * Q^beta (Q = crossings with obstacle edges)
    alpha: 0.3                # metres (the paper's 30 cm)
    beta: 4.0
    robot_radius: 0.08        # clearance, metres: a 5 cm robot with a 3 cm margin (the closed-loop benchmark's)
    shortcut: true            # polish the answer: shortcut + corner tightening (false: the paper's raw path)
    refine_rounds: 4          # (compiled) tightening sweeps (0 = shortcut only)
    polish_group_bests: true  # (compiled) polish every group's best too; publish the shortest free one
    # moving-obstacle prediction: + prediction_weight * Q_p^beta, Q_p = where a robot driving the
    # path at robot_speed meets obstacles keeping their velocities up to the horizon (and standing
    # there after it); on by default:
    # in the closed-loop benchmark it took arrivals from 40-68 % to 98-100 %, with 1 collision in 750
    # episodes (bench/closed_loop.py, README)
    prediction_horizon_s: 4.0 # seconds; 0 = off (switching it on or off is compiled)
    prediction_weight: 0.3    # metres
    robot_speed: 0.3          # m/s
    prediction_spread: 0.05   # m/s: the predicted clearance grows by this per second (the maps' setting)
    prediction_near_s: 1.5    # seconds: a predicted contact this soon counts twice in Q_p (0 = off)
    # movers may turn at once, unseen until the next plan: the drive until then keeps clear of wherever
    # they could be by then (switching it on or off is compiled; either one at 0 = off)
    prediction_turn_speed: 0.1   # m/s: how fast a mover may go after a turn (the closed loop's choice)
    prediction_replan_s: 0.1  # seconds until the next plan: the replanning period (10 Hz obstacle frames)
    # the scene
    bounds: [0.05, 0.05, 3.6, 3.6]  # planning area [xmin, ymin, xmax, ymax]; the paper's search range
    frame_id: map
    # the map (nav_msgs/OccupancyGrid on 'map', transient-local, as map_server publishes it)
    use_map: false            # (compiled) plan on the map; frames get NO_MAP until one is taken in
    map_cell_capacity: 2097152  # (compiled) cells of the largest map (2^21: the warehouse's 1.7 M fit)
    map_samples: 16           # (compiled) clearance samples per path segment
    map_occupied_threshold: 65  # cells at or above this occupancy (0-100) are obstacles
    map_unknown_is_occupied: true  # unknown cells (-1) are obstacles
    # when to plan
    plan_rate_hz: 0.0         # 0 = on every obstacle frame; > 0 = timer
    sync_timeout_s: 0.05      # a frame waits this long for its start and goal
    # the published path
    path_resolution: 0.0      # metres between poses (0 = the waypoints only)
    use_final_approach_orientation: false  # true: the last pose faces along the last segment, not the goal's heading
    publish_markers: true
    autostart: true           # configure and activate at start-up; false: a lifecycle manager brings it up
    diagnostics_period_s: 1.0
