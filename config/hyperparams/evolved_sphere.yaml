sepso_hyperparams:
  version: 1
  metadata: {name: evolved_sphere, source: 'sepso_planner evolve (HSEF: H-SEPSO over
      batched L-SEPSO)', problem: sphere, objective: lfv, scenario: null, frames: null,
    frame_step: null, frame: null, candidates_per_group: 4, repeats: 4, aggregate: geomean,
    iterations: 1400, final_repeats: 32, groups: 8, particles: 10, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: null, no_path_penalty: null, evolutions: 40,
    score: 0.023492743629212776, best_score_seen: 0.00012026980532933279, package_version: 0.1.0,
    date: '2026-12-13T05:05:37+00:00'}
  groups:
  - {c1: 1.932546, c2: 2.363206, c3: 3.0, w_init: 1.0, w_end: 0.321187, v_limit: 0.473157}
  - {c1: 0.0, c2: 3.0, c3: 2.473909, w_init: 0.0, w_end: 0.675217, v_limit: 1.0}
  - {c1: 2.564072, c2: 1.176765, c3: 3.0, w_init: 1.0, w_end: 0.561613, v_limit: 0.01}
  - {c1: 1.833741, c2: 1.465572, c3: 0.807327, w_init: 0.0, w_end: 0.979882, v_limit: 0.587973}
  - {c1: 1.407151, c2: 3.0, c3: 2.144458, w_init: 0.0, w_end: 0.492157, v_limit: 1.0}
  - {c1: 0.597818, c2: 2.459341, c3: 0.0, w_init: 0.0, w_end: 0.713314, v_limit: 0.395655}
  - {c1: 2.775565, c2: 2.919367, c3: 0.0, w_init: 0.385038, w_end: 0.0, v_limit: 0.520386}
  - {c1: 0.555341, c2: 0.0, c3: 1.016748, w_init: 0.679736, w_end: 0.815151, v_limit: 0.213897}
