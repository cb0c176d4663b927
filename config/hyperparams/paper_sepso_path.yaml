# The paper's Table hyper8path: the lower-level parameters that the paper's
# self-evolution found for dynamic path planning (500 evolutions).
sepso_hyperparams:
  version: 1
  metadata:
    name: paper_sepso_path
    source: "Xin et al., SEPSO paper, Table hyper8path"
    problem: path
  groups:
    - {c1: 1.53, c2: 1.29, c3: 1.34, w_init: 0.48, w_end: 0.19, v_limit: 0.35}
    - {c1: 1.72, c2: 1.53, c3: 1.34, w_init: 0.73, w_end: 0.28, v_limit: 0.32}
    - {c1: 1.34, c2: 1.42, c3: 1.33, w_init: 0.48, w_end: 0.21, v_limit: 0.62}
    - {c1: 1.76, c2: 1.60, c3: 1.21, w_init: 0.47, w_end: 0.30, v_limit: 0.63}
    - {c1: 1.68, c2: 1.27, c3: 1.25, w_init: 0.73, w_end: 0.36, v_limit: 0.41}
    - {c1: 1.66, c2: 1.54, c3: 1.54, w_init: 0.39, w_end: 0.16, v_limit: 0.45}
    - {c1: 1.57, c2: 1.48, c3: 1.75, w_init: 0.56, w_end: 0.34, v_limit: 0.38}
    - {c1: 1.31, c2: 1.71, c3: 1.23, w_init: 0.36, w_end: 0.25, v_limit: 0.50}
