"""Domains of our own, each knowledge plus a world implementing icarus.env.Environment."""

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
