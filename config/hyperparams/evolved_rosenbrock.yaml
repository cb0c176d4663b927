sepso_hyperparams:
  version: 1
  metadata: {name: evolved_rosenbrock, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: rosenbrock, objective: lfv, scenario: null,
    frames: null, frame_step: null, frame: null, candidates_per_group: 4, repeats: 4,
    aggregate: geomean, iterations: 1400, final_repeats: 8, groups: 8, particles: 10,
    dims: 30, seed: 0, init: paper_dtpso, iteration_weight: null, no_path_penalty: null,
    evolutions: 40, score: 37.33042910302638, best_score_seen: 30.240729812783382,
    package_version: 0.1.0, date: '2026-12-13T04:47:27+00:00'}
  groups:
  - {c1: 1.270277, c2: 0.0, c3: 3.0, w_init: 0.391846, w_end: 0.122054, v_limit: 0.526562}
  - {c1: 0.0, c2: 3.0, c3: 2.98885, w_init: 0.385439, w_end: 0.57064, v_limit: 1.0}
  - {c1: 1.470862, c2: 1.782975, c3: 3.0, w_init: 1.0, w_end: 1.0, v_limit: 0.096467}
  - {c1: 1.830743, c2: 0.005911, c3: 0.9, w_init: 0.592987, w_end: 0.369041, v_limit: 0.703147}
  - {c1: 1.470385, c2: 1.238088, c3: 3.0, w_init: 0.17239, w_end: 0.70789, v_limit: 1.0}
  - {c1: 1.659899, c2: 1.706494, c3: 0.384782, w_init: 0.0, w_end: 0.906936, v_limit: 0.662793}
  - {c1: 1.331921, c2: 1.784204, c3: 0.065061, w_init: 0.0, w_end: 0.0, v_limit: 1.0}
  - {c1: 1.408575, c2: 1.320004, c3: 1.933637, w_init: 0.578716, w_end: 0.573246,
    v_limit: 0.187843}
