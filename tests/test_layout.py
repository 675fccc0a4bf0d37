"""Layouts: validation names the block; generators are seeded and valid."""

import pytest

from domains.blocks.layout import LayoutError, Table, from_mapping, random_layout, scattered


@pytest.mark.parametrize("blocks,needle", [
    ([{"name": "b1", "x": 0.7, "y": 0}], "b1 at (0.7, 0) is off the table"),
    ([{"name": "b1", "x": 0, "y": 0}, {"name": "b2", "x": 0.03, "y": 0.01}],
     "b2 at (0.03, 0.01) overlaps block b1"),
    ([{"name": "b1", "x": 0}], "blocks[0] must be a mapping with x and y"),
    ([{"name": "b1", "x": "left", "y": 0}], "block b1: x must be a number"),
    ([{"name": "b 1", "x": 0, "y": 0}], "block name 'b 1'"),
    ([{"name": "b1", "x": 0, "y": 0}, {"name": "b1", "x": 0.2, "y": 0}], "b1: name used twice"),
])
def test_bad_layouts_name_the_block(blocks, needle):
    """Off the table, overlapping, malformed: a LayoutError naming the block and the source."""
    with pytest.raises(LayoutError) as e:
        from_mapping({"name": "mine", "blocks": blocks}, "my.yaml")
    assert needle in str(e.value) and str(e.value).startswith("my.yaml")


def test_touching_blocks_are_fine():
    """Blocks one width apart touch but do not overlap."""
    lay = from_mapping({"blocks": [{"x": 0, "y": 0}, {"x": 0.05, "y": 0}]})
    assert [b.name for b in lay.blocks] == ["b1", "b2"]


def test_generators_are_seeded_and_valid():
    """random is a function of its seed; scattered leaves gaps wider than a block."""
    t = Table()
    assert random_layout(t, 0.05, 20, seed=3) == random_layout(t, 0.05, 20, seed=3)
    assert random_layout(t, 0.05, 20, seed=3) != random_layout(t, 0.05, 20, seed=4)
    s = scattered(t, 0.05, 11)
    for a in s:
        for b in s:
            if a is not b:
                assert max(abs(a.x - b.x), abs(a.y - b.y)) > 0.1
    with pytest.raises(LayoutError):
        from_mapping({"generator": {"kind": "spiral"}}, "g.yaml")


def test_layout_keeps_its_name_and_block_names_fold_case():
    """The layout's name is its own; block names fold case like symbols."""
    lay = from_mapping({"name": "mine", "blocks": [{"name": "B1", "x": 0, "y": 0}]})
    assert lay.name == "mine" and lay.blocks[0].name == "b1"
