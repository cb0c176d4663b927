sepso_hyperparams:
  version: 1
  metadata: {name: evolved_sphere, source: 'sepso_planner evolve (HSEF: H-SEPSO over
      batched L-SEPSO)', problem: sphere, objective: lfv, scenario: null, frames: null,
    frame_step: null, frame: null, candidates_per_group: 4, repeats: 4, aggregate: geomean,
    iterations: 1400, final_repeats: 8, groups: 8, particles: 10, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: null, no_path_penalty: null, evolutions: 40,
    score: 0.010519687761342579, best_score_seen: 0.00012026980532933279, package_version: 0.1.0,
    date: '2026-12-13T04:47:07+00:00'}
  groups:
  - {c1: 1.616594, c2: 2.113283, c3: 3.0, w_init: 1.0, w_end: 0.420911, v_limit: 0.389643}
  - {c1: 0.0, c2: 3.0, c3: 2.295132, w_init: 0.002481, w_end: 0.691749, v_limit: 1.0}
  - {c1: 2.447805, c2: 1.189329, c3: 3.0, w_init: 1.0, w_end: 0.479209, v_limit: 0.01}
  - {c1: 1.96391, c2: 1.414669, c3: 0.673656, w_init: 0.0, w_end: 0.97149, v_limit: 0.397357}
  - {c1: 2.257624, c2: 3.0, c3: 2.116305, w_init: 0.0, w_end: 0.403238, v_limit: 1.0}
  - {c1: 0.423089, c2: 2.277847, c3: 0.0, w_init: 0.0, w_end: 0.806467, v_limit: 0.486217}
  - {c1: 2.902495, c2: 2.933315, c3: 0.0, w_init: 0.461591, w_end: 0.0, v_limit: 0.522016}
  - {c1: 0.355859, c2: 0.0, c3: 0.832523, w_init: 0.751217, w_end: 0.670501, v_limit: 0.182329}
