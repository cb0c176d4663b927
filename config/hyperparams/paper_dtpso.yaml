# The paper's Table hyper8: DPPSO's hand-set per-group parameters, used by
# DTPSO, DPPSO and the upper level (H-SEPSO) of the self-evolving framework.
sepso_hyperparams:
  version: 1
  metadata:
    name: paper_dtpso
    source: "Xin et al., SEPSO paper, Table hyper8 (from DPPSO)"
    problem: any
  groups:
    - {c1: 2.0, c2: 1.0, c3: 1.0, w_init: 0.4, w_end: 0.2, v_limit: 0.2}
    - {c1: 1.0, c2: 1.0, c3: 2.0, w_init: 0.7, w_end: 0.3, v_limit: 0.1}
    - {c1: 2.0, c2: 2.0, c3: 1.0, w_init: 0.8, w_end: 0.1, v_limit: 0.6}
    - {c1: 2.0, c2: 2.0, c3: 1.0, w_init: 0.8, w_end: 0.6, v_limit: 0.4}
    - {c1: 2.0, c2: 1.0, c3: 2.0, w_init: 0.2, w_end: 0.1, v_limit: 0.3}
    - {c1: 2.0, c2: 1.0, c3: 2.0, w_init: 0.9, w_end: 0.5, v_limit: 0.5}
    - {c1: 1.0, c2: 2.0, c3: 2.0, w_init: 0.4, w_end: 0.1, v_limit: 0.8}
    - {c1: 1.0, c2: 2.0, c3: 2.0, w_init: 0.9, w_end: 0.3, v_limit: 0.3}
