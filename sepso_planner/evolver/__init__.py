"""Offline self-evolution of the swarm's hyper-parameters (the paper's HSEF).

An upper swarm (H-SEPSO, :mod:`.upper`) whose particles are ``(G, 6)``
hyper-parameter tables scores each table by what the lower swarm (L-SEPSO,
:mod:`.lower`) reaches with it on a problem (:mod:`.problems`); all
candidates' lower swarms run in batched chunks.  :mod:`.objectives` turns
a lower run into a score, :mod:`.scenarios` names the scenario parts whose
scores a candidate's score is the mean of, :mod:`.chunks` cuts an
evaluation into chunks on their own random streams (:mod:`.streams`),
:mod:`.backends` runs them here or, through :mod:`.ray_backend`, on a Ray
cluster, :mod:`.workflow` runs the loop, :mod:`.monitor` keeps the history,
:mod:`.holdout` scores held-out work at the end and :mod:`.cli` is the
``evolve`` command.  Like the engine, nothing here imports rclpy, and only
:mod:`.ray_backend` imports Ray.
"""
