"""The blocks domain's placement oracle (:class:`icarus.domain.Placer`): a letter's cells
on the table, feasible as both worlds' put-downs decide (:mod:`domains.blocks.geometry`)."""

from __future__ import annotations

from collections.abc import Mapping

from icarus.match import PerceptIndex
from icarus.terms import Concept, Var

from .geometry import Placement, Scene, links, shape


class ScenePlacer:
    """A letter concept's cells in one cycle's scene."""

    def __init__(self, cells: Mapping[Var, tuple[int, int]], scene: Scene,
                 linked: Mapping[Var, set[Var]] | None = None):
        self.variables = self.cells = cells
        self.scene = scene
        self.linked = linked  # the shape's links (geometry.links): its cells' fill order

    def locates(self, obj: str) -> bool:
        return obj in self.scene.pos

    def anchored(self, var: Var, obj: str, fixed: Mapping[Var, object]) -> Placement | None:
        x, y = self.scene.pos[obj]
        cx, cy = self.cells[var]
        w = self.scene.w
        return self.scene.evaluate(self.cells, x - cx * w, y - cy * w, fixed,
                                   linked=self.linked)


def placements(concept: Concept, pi: PerceptIndex, tol: float) -> ScenePlacer | None:
    """The concept's placements in this state, or None if it is not one rigid shape."""
    cells = shape(concept)
    return None if cells is None else ScenePlacer(cells, Scene(pi, tol), links(concept))
