sepso_hyperparams:
  version: 1
  metadata: {name: evolved_sphere, source: 'sepso_planner evolve (HSEF: H-SEPSO over
      batched L-SEPSO)', problem: sphere, objective: lfv, scenario: null, frames: null,
    frame_step: null, frame: null, candidates_per_group: 4, repeats: 4, aggregate: geomean,
    iterations: 1400, final_repeats: 8, groups: 8, particles: 10, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: null, no_path_penalty: null, evolutions: 40,
    score: 0.0008719992575415979, best_score_seen: 0.00012026980532933279, package_version: 0.1.0,
    date: '2026-12-13T04:00:52+00:00'}
  groups:
  - {c1: 1.829607, c2: 2.299959, c3: 3.0, w_init: 1.0, w_end: 0.355482, v_limit: 0.420379}
  - {c1: 0.0, c2: 3.0, c3: 2.359811, w_init: 0.01426, w_end: 0.641979, v_limit: 1.0}
  - {c1: 2.557288, c2: 1.095922, c3: 3.0, w_init: 1.0, w_end: 0.514607, v_limit: 0.01}
  - {c1: 1.839604, c2: 1.411195, c3: 0.743816, w_init: 0.0, w_end: 0.922658, v_limit: 0.569075}
  - {c1: 1.350885, c2: 3.0, c3: 1.969173, w_init: 0.0, w_end: 0.451825, v_limit: 1.0}
  - {c1: 0.759322, c2: 2.24906, c3: 0.0, w_init: 0.010232, w_end: 0.69129, v_limit: 0.392942}
  - {c1: 2.67683, c2: 2.896431, c3: 0.0, w_init: 0.43555, w_end: 0.0, v_limit: 0.495323}
  - {c1: 0.644103, c2: 0.108223, c3: 0.99932, w_init: 0.733925, w_end: 0.754798, v_limit: 0.224816}
