sepso_hyperparams:
  version: 1
  metadata: {name: evolved_path, source: 'sepso_planner evolve (HSEF: H-SEPSO over
      batched L-SEPSO)', problem: path, objective: episode, scenario: paper, frames: 30,
    frame_step: 3, frame: null, candidates_per_group: 2, repeats: 1, aggregate: null,
    iterations: null, final_repeats: 8, groups: 8, particles: 170, dims: 30, seed: 0,
    init: paper_dtpso, iteration_weight: 0.005, no_path_penalty: 10.0, evolutions: 25,
    score: 3.9400950868415108, best_score_seen: 3.903429472094983, package_version: 0.1.0,
    date: '2026-12-13T04:15:07+00:00'}
  groups:
  - {c1: 0.871795, c2: 2.863511, c3: 1.844459, w_init: 0.956234, w_end: 0.238398,
    v_limit: 0.338233}
  - {c1: 2.038673, c2: 1.712611, c3: 0.762023, w_init: 0.0, w_end: 0.280813, v_limit: 0.328426}
  - {c1: 0.739942, c2: 0.270545, c3: 0.544349, w_init: 0.52711, w_end: 0.540198, v_limit: 0.970849}
  - {c1: 2.690832, c2: 1.810219, c3: 0.0, w_init: 0.325543, w_end: 0.679419, v_limit: 1.0}
  - {c1: 2.976631, c2: 2.94451, c3: 2.520298, w_init: 0.843001, w_end: 0.277203, v_limit: 0.896479}
  - {c1: 0.679096, c2: 1.081226, c3: 1.792083, w_init: 0.109317, w_end: 0.767791,
    v_limit: 0.849769}
  - {c1: 1.142913, c2: 1.535154, c3: 1.667039, w_init: 0.025372, w_end: 0.058198,
    v_limit: 0.42768}
  - {c1: 0.188917, c2: 2.880521, c3: 1.104283, w_init: 0.588665, w_end: 0.413377,
    v_limit: 0.717952}
