"""Offline self-evolution of the swarm's hyper-parameters (the paper's HSEF).

An upper swarm (H-SEPSO, :mod:`.upper`) whose particles are ``(G, 6)``
hyper-parameter tables scores each table by what the lower swarm (L-SEPSO,
:mod:`.lower`) reaches with it on a problem (:mod:`.problems`); all
candidates' lower swarms run as one tensor batch.  :mod:`.objectives` turns
a lower run into a score, :mod:`.workflow` runs the loop, :mod:`.monitor`
keeps the history and :mod:`.cli` is the ``evolve`` command.  Like the
engine, nothing here imports rclpy.
"""
