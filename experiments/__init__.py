import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback
