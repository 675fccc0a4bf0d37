"""Means-ends problem solving, the three variants, and learning (paper Sections III, IV)."""

import pytest

from domains.blocks import DOMAIN as BLOCKS
from icarus.errors import IcarusError
from icarus.knowledge import load_text
from icarus.learning import canonical
from icarus.parser import parse_knowledge
from tests.core_helpers import PRIMITIVE, T_GOAL, blocks, episode, events, failed_actions, layout


def subgoal_events(recs):
    return [e["subgoal"] for e in events(recs, "subgoal")]


def test_partial_l_extended_three_moves_with_the_papers_steps():
    """extended on Fig. 4: 3 moves; decomposition 2x + 4y; a binding set satisfying 1x + 2y;
    the three free blocks instantiated; an x subgoal first, then the two y in sequence."""
    agent, recs, world = episode(layout("partial_L"))
    assert agent.success and agent.moves == 3
    (dec,) = [e for e in events(recs, "decompose") if e["goal"] == T_GOAL]
    assert dec["counts"] == {"next-on-x-axis": 2, "next-on-y-axis": 4}
    (b,) = events(recs, "bindings")
    assert b["satisfied_counts"] == {"next-on-x-axis": 1, "next-on-y-axis": 2}
    assert len(b["left_out"]) == 3
    (inst,) = events(recs, "instantiate")
    assert sorted(inst["free_objects"].values()) == ["b5", "b6", "b7"]
    order = subgoal_events(recs)
    assert [s.split()[0] for s in order] == ["(next-on-x-axis", "(next-on-y-axis", "(next-on-y-axis"]
    assert events(recs, "subgoal")[0]["achievable_now"] is True
    second, third = order[1], order[2]
    # the second places the block the third builds on
    assert second.split()[2].rstrip(")") == third.split()[1]
    final = world.block_positions()
    assert {k: v[:2] for k, v in final.items() if k in "b1 b2 b3 b4"} == {
        "b1": (-0.05, 0.1), "b2": (0.0, 0.1), "b3": (0.0, 0.05), "b4": (0.0, 0.0)}  # L untouched


def test_original_with_underspecified_goal_is_unsatisfiable():
    """original treats ?b1 ... as constants: the run ends, unsuccessful, with the reason."""
    agent, recs, _ = episode(layout("partial_L"), variant="original")
    assert agent.success is False and agent.moves == 0 and recs[-1].done
    assert "treats the goal's variables" in agent.failure_reason
    assert events(recs, "variables-as-constants")


def test_original_grounded_by_name_succeeds_with_more_moves():
    """Grounded in block-name order, original builds the T, in more moves than 3."""
    agent, recs, _ = episode(layout("partial_L"), variant="original", grounding="name")
    assert agent.success and agent.moves == 9
    assert events(recs, "grounded")[0]["result"] == "(letter-t b1 b2 b3 b4 b5 b6 b7)"


def test_original_grounded_at_random_is_seeded():
    """A seeded random grounding: the same seed, the same run; most draws succeed, each
    with more moves than extended; a draw that cannot be built ends with a reason."""
    results = []
    for seed in range(10):
        a, _, _ = episode(layout("partial_L"), variant="original", grounding="random", seed=seed)
        b, _, _ = episode(layout("partial_L"), variant="original", grounding="random", seed=seed)
        assert (a.success, a.moves, a.cycle) == (b.success, b.moves, b.cycle)
        results.append(a)
    assert sum(a.success for a in results) >= 5
    assert all(a.moves > 3 for a in results if a.success)
    assert all(a.failure_reason for a in results if not a.success)


def test_learned_skills_print_save_and_load_with_no_problem_solving(tmp_path):
    """Learned skills print in the knowledge syntax; loaded, the task needs 0 problem solving."""
    agent, recs, _ = episode(layout("partial_L"))
    text = agent.learned_skills_text()
    assert "(letter-t ?block1" in text and ":start" in text
    assert parse_knowledge(text, "learned").skills == agent.learned_skills
    path = tmp_path / "learned_skills.lisp"
    path.write_text(text)
    again, recs2, _ = episode(layout("partial_L"), extra=[path])
    assert again.success and again.moves == 3
    assert again.problem_solving_cycles == 0 and not again.learned_skills
    assert not any(r.problem_solving for r in recs2)


@pytest.mark.parametrize("variant", ["extended", "optimal"])
def test_carried_skills_do_not_hurt_other_layouts(tmp_path, variant):
    """A letter skill learned on partial_L, carried to layouts where its start does not
    hold: the underspecified goal is still decomposed with chosen bindings (not skill-chained
    on percept-order bindings), so every task succeeds with the fresh move count."""
    agent, _, _ = episode(layout("partial_L"), variant=variant)
    path = tmp_path / "learned.lisp"
    path.write_text(agent.learned_skills_text())
    for lay in (layout("scattered"), layout("random", seed=1), layout("random", seed=3)):
        fresh, _, _ = episode(lay, variant=variant)
        carry, recs, _ = episode(lay, variant=variant, extra=[path])
        assert fresh.success and carry.success, (lay.name, carry.failure_reason)
        assert carry.moves == fresh.moves
        assert not events(recs, "skill-chain") or events(recs, "decompose")


def test_skill_learned_on_one_layout_applies_on_another(tmp_path):
    """The letter skill learned from scattered blocks needs no problem solving on the same
    layout moved as a whole; where its start holds but its put-downs would leave the table
    (moved against the table's edge), problem solving repairs what it built."""
    agent, _, _ = episode(layout("scattered"))
    path = tmp_path / "learned.lisp"
    path.write_text(agent.learned_skills_text())
    base = layout("scattered").blocks
    for (dx, dy), zero_ps in (((0.05, 0.05), True), ((0.15, 0.2), True), ((0.0, 0.05), False)):
        shifted = blocks(*[(round(b.x + dx, 4), round(b.y + dy, 4)) for b in base])
        fresh, _, _ = episode(shifted)
        carry, _, _ = episode(shifted, extra=[path])
        assert fresh.success and carry.success, (dx, dy, carry.failure_reason)
        assert fresh.problem_solving_cycles > 0
        if zero_ps:
            assert carry.problem_solving_cycles == 0 and carry.moves == fresh.moves
        else:
            assert 0 < carry.problem_solving_cycles < fresh.problem_solving_cycles


@pytest.mark.parametrize("variant", ["extended", "optimal"])
def test_relations_holding_in_the_wrong_place_are_redone(variant):
    """Five blocks in a column at the table's left edge, one beside its top: the column's
    y relations hold but cannot be the stem (the crossbar would leave the table), so the
    chosen T is built beside it: the four column blocks and the far one move (5 moves)."""
    lay = blocks((-0.55, -0.2), (-0.55, -0.25), (-0.55, -0.15), (-0.55, -0.1), (-0.55, -0.05),
                 (-0.5, -0.05), (0.35, -0.2))
    agent, recs, _ = episode(lay, variant=variant)
    assert agent.success, agent.failure_reason
    assert agent.moves == 5 and not failed_actions(recs)


def test_concept_chaining_learns_ordered_subgoals_with_start():
    """(G :start (P) :subgoals (A C B)): the achieved order, and what held at the start."""
    agent, recs, _ = episode(layout("partial_L"))
    (t,) = [s for s in agent.learned_skills if s.head.pred == "letter-t"]
    assert [g.pred for g in t.subgoals] == ["next-on-x-axis", "next-on-y-axis", "next-on-y-axis"]
    starts = {x.pred for x in t.start}
    assert {"next-on-x-axis", "next-on-y-axis", "free"} <= starts  # the L that held; free blocks
    assert not any(x in t.start for x in t.subgoals)  # achieved subgoals are not preconditions


def test_skill_chaining_learns_recursive_skill_and_rerun_needs_no_solving(tmp_path):
    """Without pick-and-place skills: (G :subgoals (P G)) is learned (its :start the chained
    skill's other preconditions); loaded, the task needs no problem solving."""
    agent, recs, _ = episode(layout("partial_L"), files=PRIMITIVE)
    assert agent.success and agent.moves == 3
    chained = [s for s in agent.learned_skills if s.subgoals and s.subgoals[-1] == s.head]
    assert chained and all(len(s.subgoals) == 2 for s in chained)
    assert all(s.subgoals[0] not in s.start for s in chained)  # P is achieved, not required
    assert {s.head.pred for s in chained} >= {"next-on-x-axis", "next-on-y-axis"}
    assert events(recs, "skill-chain")
    canon = [canonical(s) for s in agent.learned_skills]
    assert len(canon) == len(set(canon))  # nothing learned twice up to renaming
    path = tmp_path / "learned.lisp"
    path.write_text(agent.learned_skills_text())
    again, _, _ = episode(layout("partial_L"), files=PRIMITIVE, extra=[path])
    assert again.success and again.moves == 3 and again.problem_solving_cycles == 0
    assert not again.learned_skills  # everything it would learn it already knows


def test_depth_limit_ends_run_with_reason():
    """A depth limit too small for the problem: the run ends with the reason, no loop."""
    from domains.blocks.world import KinematicWorld
    from icarus.agent import Agent, AgentConfig, SolverConfig
    from icarus.knowledge import parse_goal
    from icarus.runner import run_episode
    from tests.core_helpers import knowledge

    agent = Agent(knowledge(PRIMITIVE), parse_goal(T_GOAL),
                  AgentConfig(SolverConfig("extended", depth_limit=1)), BLOCKS)
    recs = list(run_episode(agent, KinematicWorld(layout("partial_L")), 100))
    assert agent.success is False and recs[-1].done
    assert "depth limit 1" in agent.failure_reason or "failed" in agent.failure_reason
    assert len(recs) < 100


def test_goal_stack_never_holds_a_goal_twice():
    """A goal already on the stack is rejected, in every run here."""
    for files in (None, PRIMITIVE):
        for variant, grounding in (("extended", "none"), ("original", "name")):
            _, recs, _ = episode(layout("partial_L"), variant=variant, grounding=grounding,
                                 files=files)
            for r in recs:
                assert len(set(r.goal_stack)) == len(r.goal_stack), r.goal_stack


def test_not_enough_blocks_fails_cleanly():
    """A T with five blocks cannot be built: the run ends with a reason."""
    lay = blocks((0.3, -0.15), (-0.3, -0.15), (0.35, 0.15), (-0.35, 0.15), (0.0, 0.0))
    for variant in ("extended", "optimal"):
        agent, recs, _ = episode(lay, variant=variant)
        assert agent.success is False and agent.moves == 0
        assert "no " in agent.failure_reason and recs[-1].done


def test_goal_constants_are_kept():
    """(letter-t ?b1 b6 ?b3 ...) builds a T whose centre is b6."""
    for variant in ("extended", "optimal"):
        goal = "(letter-t ?b1 b6 ?b3 ?b4 ?b5 ?b6 ?b7)"
        agent, recs, _ = episode(layout("partial_L"), goal, variant=variant)
        assert agent.success
        ts = [b for b in recs[-1].beliefs if b.startswith("(letter-t ")]
        assert any(b.split()[2] == "b6" for b in ts)


def test_complete_t_needs_no_move():
    """The goal holds at once: 0 moves, 0 problem solving."""
    for variant in ("extended", "optimal"):
        agent, _, _ = episode(layout("complete_T"), variant=variant)
        assert agent.success and agent.moves == 0 and agent.problem_solving_cycles == 0


def test_unknown_variant_is_an_error_listing_variants():
    """A typo in the solver name is a clear error."""
    from icarus.agent import SolverConfig

    with pytest.raises(ValueError) as e:
        SolverConfig("orignal")
    assert "original, extended, optimal" in str(e.value)


def test_backtracks_to_another_binding_set_when_a_subgoal_fails():
    """If the world refuses the first placement, the solver backtracks and still succeeds."""
    from domains.blocks.world import KinematicWorld
    from icarus.agent import Agent, AgentConfig, SolverConfig
    from icarus.knowledge import parse_goal
    from icarus.runner import run_episode
    from tests.core_helpers import knowledge

    class Refuses(KinematicWorld):
        """Refuses, for good, the spot of the first put-down the agent tries."""

        bad = None

        def _release(self, args):
            self.bad = self.bad or (args[1], args[2])
            if abs(args[1] - self.bad[0]) < 0.01 and abs(args[2] - self.bad[1]) < 0.01:
                return "that spot is out of order"
            return super()._release(args)

    lay = layout({"name": "scattered", "generator": {"kind": "scattered", "count": 7}})
    agent = Agent(knowledge(), parse_goal(T_GOAL), AgentConfig(SolverConfig("extended")), BLOCKS)
    recs = list(run_episode(agent, Refuses(lay), 300))
    assert events(recs, "action-failed")
    assert events(recs, "backtrack")
    assert agent.success


def test_knowledge_with_a_failed_load_is_reported():
    """A letter using an undefined relation is a load-time error, not a solver crash."""
    with pytest.raises(IcarusError):
        load_text("(create-concepts ((letter-x ?a ?b) :percepts ((block ?a) (block ?b)) "
                  ":relations ((diagonal ?a ?b))))")
