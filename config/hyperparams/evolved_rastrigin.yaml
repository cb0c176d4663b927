sepso_hyperparams:
  version: 1
  metadata: {name: evolved_rastrigin, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: rastrigin, objective: lfv, scenario: null,
    frames: null, frame_step: null, frame: null, candidates_per_group: 4, repeats: 4,
    aggregate: geomean, iterations: 1400, final_repeats: 8, groups: 8, particles: 10,
    dims: 30, seed: 0, init: paper_dtpso, iteration_weight: null, no_path_penalty: null,
    evolutions: 40, score: 7.924959464936524e-37, best_score_seen: 0.007186626603987832,
    package_version: 0.1.0, date: '2026-12-13T03:55:25+00:00'}
  groups:
  - {c1: 2.0, c2: 1.0, c3: 1.0, w_init: 0.4, w_end: 0.2, v_limit: 0.2}
  - {c1: 1.0, c2: 1.0, c3: 2.0, w_init: 0.7, w_end: 0.3, v_limit: 0.1}
  - {c1: 2.0, c2: 2.0, c3: 1.0, w_init: 0.8, w_end: 0.1, v_limit: 0.6}
  - {c1: 2.0, c2: 2.0, c3: 1.0, w_init: 0.8, w_end: 0.6, v_limit: 0.4}
  - {c1: 2.0, c2: 1.0, c3: 2.0, w_init: 0.2, w_end: 0.1, v_limit: 0.3}
  - {c1: 2.0, c2: 1.0, c3: 2.0, w_init: 0.9, w_end: 0.5, v_limit: 0.5}
  - {c1: 1.0, c2: 2.0, c3: 2.0, w_init: 0.4, w_end: 0.1, v_limit: 0.8}
  - {c1: 1.0, c2: 2.0, c3: 2.0, w_init: 0.9, w_end: 0.3, v_limit: 0.3}
