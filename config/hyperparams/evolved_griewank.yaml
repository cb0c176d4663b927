sepso_hyperparams:
  version: 1
  metadata: {name: evolved_griewank, source: 'sepso_planner evolve (HSEF: H-SEPSO
      over batched L-SEPSO)', problem: griewank, objective: lfv, scenario: null, frames: null,
    frame_step: null, frame: null, candidates_per_group: 4, repeats: 4, aggregate: geomean,
    iterations: 1400, final_repeats: 32, groups: 8, particles: 10, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: null, no_path_penalty: null, evolutions: 40,
    score: 1.9800039383794544e-06, best_score_seen: 9.267953916089912e-08, package_version: 0.1.0,
    date: '2026-12-13T05:07:51+00:00'}
  groups:
  - {c1: 1.371917, c2: 3.0, c3: 0.137589, w_init: 0.708624, w_end: 0.218307, v_limit: 0.9839}
  - {c1: 0.251452, c2: 0.0, c3: 2.93836, w_init: 1.0, w_end: 1.0, v_limit: 0.99974}
  - {c1: 0.048944, c2: 2.736833, c3: 2.955952, w_init: 0.065052, w_end: 0.41104, v_limit: 0.977079}
  - {c1: 2.899668, c2: 0.73172, c3: 0.206235, w_init: 0.971024, w_end: 0.051862, v_limit: 0.499983}
  - {c1: 3.0, c2: 2.759596, c3: 0.760648, w_init: 0.051557, w_end: 0.485339, v_limit: 0.499208}
  - {c1: 2.489489, c2: 2.04264, c3: 1.5332, w_init: 0.423518, w_end: 0.264178, v_limit: 0.951936}
  - {c1: 2.92297, c2: 1.001909, c3: 1.835908, w_init: 0.753358, w_end: 0.422044, v_limit: 0.908745}
  - {c1: 0.828484, c2: 0.207499, c3: 0.251302, w_init: 0.051098, w_end: 0.973853,
    v_limit: 0.424614}
