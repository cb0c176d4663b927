sepso_hyperparams:
  version: 1
  metadata: {name: evolved_path, source: 'sepso_planner evolve (HSEF: H-SEPSO over
      batched L-SEPSO)', problem: path, objective: episode, scenario: paper, frames: 30,
    frame_step: 3, frame: null, candidates_per_group: 2, repeats: 1, aggregate: null,
    iterations: null, final_repeats: 8, groups: 8, particles: 170, dims: null, seed: 0,
    init: paper_dtpso, iteration_weight: 0.005, no_path_penalty: 10.0, evolutions: 25,
    score: 3.9138902550168106, best_score_seen: 3.8818200341104196, package_version: 0.1.0,
    date: '2026-12-13T04:55:53+00:00'}
  groups:
  - {c1: 2.4, c2: 0.6, c3: 0.589218, w_init: 0.660565, w_end: 0.739811, v_limit: 0.112882}
  - {c1: 0.0, c2: 0.0, c3: 0.6, w_init: 1.0, w_end: 1.0, v_limit: 0.01}
  - {c1: 0.259548, c2: 0.0, c3: 0.0, w_init: 0.979295, w_end: 0.0, v_limit: 0.75537}
  - {c1: 3.0, c2: 0.6, c3: 3.0, w_init: 0.0, w_end: 0.0, v_limit: 0.025542}
  - {c1: 2.4, c2: 3.0, c3: 0.0, w_init: 1.0, w_end: 0.932269, v_limit: 0.175093}
  - {c1: 0.409378, c2: 2.4, c3: 0.137693, w_init: 1.0, w_end: 0.950827, v_limit: 0.208}
  - {c1: 3.0, c2: 3.0, c3: 3.0, w_init: 0.0, w_end: 0.079078, v_limit: 0.868012}
  - {c1: 2.4, c2: 2.607906, c3: 0.0, w_init: 0.879009, w_end: 0.41481, v_limit: 0.802}
