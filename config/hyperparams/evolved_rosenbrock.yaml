sepso_hyperparams:
  version: 1
  metadata: {name: evolved_rosenbrock, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: rosenbrock, objective: lfv, scenario: null,
    frames: null, frame_step: null, frame: null, candidates_per_group: 4, repeats: 4,
    aggregate: geomean, iterations: 1400, final_repeats: 32, groups: 8, particles: 10,
    dims: 30, seed: 0, init: paper_dtpso, iteration_weight: null, no_path_penalty: null,
    evolutions: 40, score: 41.8651846398995, best_score_seen: 30.240729812783382,
    package_version: 0.1.0, date: '2026-12-13T05:06:11+00:00'}
  groups:
  - {c1: 1.084251, c2: 0.0, c3: 2.976, w_init: 0.324199, w_end: 0.176024, v_limit: 0.576041}
  - {c1: 0.067817, c2: 3.0, c3: 2.749604, w_init: 0.341995, w_end: 0.641981, v_limit: 0.994986}
  - {c1: 1.200499, c2: 1.382825, c3: 3.0, w_init: 1.0, w_end: 0.953976, v_limit: 0.075976}
  - {c1: 2.001378, c2: 0.003789, c3: 0.685791, w_init: 0.625507, w_end: 0.325055,
    v_limit: 0.752435}
  - {c1: 1.772294, c2: 1.10517, c3: 3.0, w_init: 0.258699, w_end: 0.656903, v_limit: 1.0}
  - {c1: 1.557171, c2: 1.845898, c3: 0.625813, w_init: 0.010389, w_end: 0.788449,
    v_limit: 0.610601}
  - {c1: 1.079222, c2: 1.958102, c3: 0.053949, w_init: 0.01646, w_end: 0.0, v_limit: 0.945217}
  - {c1: 1.280111, c2: 1.03873, c3: 2.054566, w_init: 0.495755, w_end: 0.527184, v_limit: 0.265358}
