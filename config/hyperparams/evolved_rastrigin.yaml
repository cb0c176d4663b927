sepso_hyperparams:
  version: 1
  metadata: {name: evolved_rastrigin, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: rastrigin, objective: lfv, scenario: null,
    frames: null, frame_step: null, frame: null, candidates_per_group: 4, repeats: 4,
    aggregate: geomean, iterations: 1400, final_repeats: 32, groups: 8, particles: 10,
    dims: 30, seed: 0, init: paper_dtpso, iteration_weight: null, no_path_penalty: null,
    evolutions: 40, score: 0.008567764913836493, best_score_seen: 0.007186626603987832,
    package_version: 0.1.0, date: '2026-12-13T05:06:53+00:00'}
  groups:
  - {c1: 0.028765, c2: 1.525354, c3: 2.702343, w_init: 0.961539, w_end: 0.030472,
    v_limit: 0.602012}
  - {c1: 2.89072, c2: 2.862792, c3: 2.029296, w_init: 0.716878, w_end: 1.0, v_limit: 0.671143}
  - {c1: 2.065088, c2: 1.89689, c3: 0.957752, w_init: 0.986239, w_end: 0.713197, v_limit: 0.500001}
  - {c1: 0.040029, c2: 1.955786, c3: 2.821575, w_init: 0.594795, w_end: 0.986143,
    v_limit: 0.916934}
  - {c1: 0.315394, c2: 2.233491, c3: 1.962766, w_init: 0.008784, w_end: 0.794381,
    v_limit: 0.872337}
  - {c1: 1.993505, c2: 2.466933, c3: 2.31027, w_init: 0.62428, w_end: 0.974531, v_limit: 0.81053}
  - {c1: 2.929082, c2: 0.090938, c3: 1.11277, w_init: 0.361341, w_end: 0.240212, v_limit: 0.299465}
  - {c1: 1.707108, c2: 1.910886, c3: 1.578262, w_init: 0.21635, w_end: 0.044788, v_limit: 0.066076}
