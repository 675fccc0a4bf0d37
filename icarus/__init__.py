"""ICARUS: concepts, skills, inference, teleoreactive execution, means-ends problem solving
and skill learning. Pure Python; no simulator, viewer, recorder or config library here."""

__version__ = "0.1.0"

import icarus.scripts  # noqa: F401, E402 - refuses a library module run as a script
