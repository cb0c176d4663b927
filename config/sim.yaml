# Parameters of the simulator node (ros2 run sepso_planner sim --ros-args --params-file config/sim.yaml).
# Defaults equal the node's declared defaults; a test keeps them in step.
sim:
  ros__parameters:
    scenario: paper           # config/scenarios/<name>.yaml, a path, or 'random' (seeded)
    rate_hz: 10.0             # frames per wall-clock second
    time_scale: 1.0           # scene seconds per wall second; the paper's 1 s per frame at 10 Hz is 10.0
    seed: 0
    random_discs: 0           # walkers (0.25 m discs) in 'random' scenarios
    frame_id: map
    lockstep: false           # advance only after the plan for the current frame arrives
    lockstep_timeout_s: 5.0   # 0 = wait forever
    follow_plan: false        # closed loop: the start drives along the latest plan
    robot_speed: 0.2          # m/s, with follow_plan
    wait_for_subscribers: 0   # hold the first frame until obstacles, start and goal each have this many subscribers
