sepso_hyperparams:
  version: 1
  metadata: {name: evolved_griewank, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: griewank, objective: lfv, scenario: null, frames: null,
    frame_step: null, frame: null, candidates_per_group: 4, repeats: 4, aggregate: geomean,
    iterations: 1400, final_repeats: 8, groups: 8, particles: 10, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: null, no_path_penalty: null, evolutions: 40,
    score: 9.197990279713602e-08, best_score_seen: 6.06408134093469e-81, package_version: 0.1.0,
    date: '2026-12-13T04:00:19+00:00'}
  groups:
  - {c1: 1.745584, c2: 3.0, c3: 0.0, w_init: 0.680862, w_end: 0.441104, v_limit: 1.0}
  - {c1: 0.125685, c2: 0.0, c3: 3.0, w_init: 1.0, w_end: 1.0, v_limit: 1.0}
  - {c1: 0.0, c2: 2.999628, c3: 3.0, w_init: 0.073794, w_end: 0.418597, v_limit: 0.903295}
  - {c1: 3.0, c2: 1.144502, c3: 0.0, w_init: 1.0, w_end: 0.095475, v_limit: 0.500032}
  - {c1: 3.0, c2: 3.0, c3: 0.448174, w_init: 0.0, w_end: 0.679054, v_limit: 0.445583}
  - {c1: 2.783886, c2: 2.106746, c3: 1.30233, w_init: 0.155055, w_end: 0.081044, v_limit: 1.0}
  - {c1: 2.67238, c2: 1.59841, c3: 1.589297, w_init: 0.912063, w_end: 0.449246, v_limit: 0.874768}
  - {c1: 0.935422, c2: 0.160585, c3: 0.0, w_init: 0.0, w_end: 1.0, v_limit: 0.415849}
