sepso_hyperparams:
  version: 1
  metadata: {name: evolved_rosenbrock, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: rosenbrock, objective: lfv, scenario: null,
    frames: null, frame: null, candidates_per_group: 4, repeats: 4, aggregate: geomean,
    iterations: 1400, final_repeats: 8, groups: 8, particles: 10, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: null, no_path_penalty: null, evolutions: 40,
    score: 32.950748680603816, best_score_seen: 30.240729812783382, package_version: 0.1.0,
    date: '2026-12-13T03:47:06+00:00'}
  groups:
  - {c1: 0.512767, c2: 0.0, c3: 2.372085, w_init: 0.23068, w_end: 0.222158, v_limit: 0.780333}
  - {c1: 0.110713, c2: 2.901129, c3: 2.604403, w_init: 0.208874, w_end: 0.709081,
    v_limit: 1.0}
  - {c1: 0.799674, c2: 1.256144, c3: 3.0, w_init: 0.882168, w_end: 0.947224, v_limit: 0.055007}
  - {c1: 2.514527, c2: 0.0, c3: 0.081446, w_init: 0.723021, w_end: 0.18828, v_limit: 0.930924}
  - {c1: 1.959475, c2: 0.569579, c3: 3.0, w_init: 0.336449, w_end: 0.461833, v_limit: 1.0}
  - {c1: 1.094004, c2: 2.421982, c3: 1.077144, w_init: 0.00814, w_end: 0.701944, v_limit: 0.393454}
  - {c1: 1.005569, c2: 2.39807, c3: 0.153136, w_init: 0.079539, w_end: 0.0, v_limit: 0.91073}
  - {c1: 0.846125, c2: 0.730548, c3: 2.594937, w_init: 0.366663, w_end: 0.297996,
    v_limit: 0.397868}
