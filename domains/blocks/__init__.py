"""The blocks world of the paper: letters built from blocks on a table, by a humanoid.

Layouts (:mod:`.layout`), the kinematic world (:mod:`.world`; the MuJoCo world is in
``robot/``), faults injected into either (:mod:`.faults`). Knowledge: ``conf/knowledge/``.
"""
