"""The benchmark sections, registered by name: adding a section is one line here.

A section is a module with a function of the section's name, ``NAME(quick, repeats) -> dict``
(JSON-able data), and beside it:

- ``NAME_rows(data) -> [(benchmark, case, result), ...]``: its rows of the printed table;
- ``NAME_figures(data) -> {figure: number}`` (optional): the figures compared before/after
  (against the baseline ``benchmark.json``); the data may also hold ``same_run``, a list of
  ``{"figure", "old", "new", "old_label"}`` measured in the same run with an old code path;
- ``NAME_plot(data, out_dir) -> [png names]`` (optional), ``NAME_text(data) -> str``
  (optional: printed instead of the table when the section runs alone).

Modules are imported when their section runs, so a section's heavy imports stay its own.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback


@dataclass(frozen=True)
class Section:
    name: str
    module: str  # dotted module path
    repeats: tuple[int | None, int | None] = (None, None)  # default repeats (full, quick)

    def part(self, suffix: str = ""):
        """The module's ``NAME`` + ``suffix`` function, or None if it has none."""
        return getattr(importlib.import_module(self.module), self.name + suffix, None)


SECTIONS = {s.name: s for s in (
    Section("inference", "experiments.bench.core", (21, 3)),
    Section("bindings", "experiments.bench.core", (11, 3)),
    Section("episode", "experiments.bench.episodes", (21, 3)),
    Section("mujoco", "experiments.bench.episodes", (3, 1)),
    Section("recording", "experiments.bench.episodes"),
    Section("moves", "experiments.bench.episodes"),
    Section("sweep", "experiments.bench.sweep"),
    Section("incremental", "experiments.bench_inference"),
    Section("grasp", "experiments.bench_grasp"),
)}
