# The paper's Table hyper1: standard single-group PSO (no team term, c3 = 0).
sepso_hyperparams:
  version: 1
  metadata:
    name: paper_pso
    source: "Xin et al., SEPSO paper, Table hyper1"
    problem: any
  groups:
    - {c1: 2.0, c2: 2.0, c3: 0.0, w_init: 0.9, w_end: 0.4, v_limit: 0.5}
