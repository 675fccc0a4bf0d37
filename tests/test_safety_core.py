"""Safety of the cognitive core (issue 11): bounded inference, actions checked before a world
is built, one definition of "on the table", MuJoCo kept inside the output folder."""

from __future__ import annotations

import signal
from contextlib import contextmanager

import pytest

from domains.blocks import DOMAIN as BLOCKS
from domains.blocks.world import KinematicWorld
from icarus.agent import Agent, AgentConfig
from icarus.budget import DEFAULT_BUDGET, Budget, InferenceBudgetError
from icarus.env import Percept
from icarus.errors import KnowledgeError
from icarus.execute import action_uses, check_actions
from icarus.infer import Inference
from icarus.knowledge import load_knowledge, load_text, parse_goal
from icarus.match import PerceptIndex
from icarus.parser import parse_knowledge
from tests.core_helpers import DEFAULT, T_GOAL, blocks, knowledge


@contextmanager
def deadline(seconds: int):
    """Fail (instead of hanging) if the block takes longer than ``seconds``."""
    def fire(signum, frame):
        raise AssertionError(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, fire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def grid(n: int, gap: float = 0.05) -> list[Percept]:
    """``n`` blocks on a square grid (touching at gap 0.05), gripper, a large table, reach."""
    side = int(n ** 0.5) + 1
    out = [Percept("block", f"b{i + 1}", (("x", round((i % side) * gap, 4)),
                                          ("y", round((i // side) * gap, 4)), ("z", 0.775),
                                          ("width", 0.05), ("shape", "cube")))
           for i in range(n)]
    big = (("xmin", -10.0), ("xmax", 10.0), ("ymin", -10.0), ("ymax", 10.0))
    return out + [Percept("gripper", "g-right", (("status", "empty"),)),
                  Percept("table", "t1", big + (("height", 0.75),)),
                  Percept("robot", "mahru", tuple((f"reach-{k}", v) for k, v in big))]


SIX = """(create-concepts
  ((six ?a ?b ?c ?d ?e ?f)
   :percepts ((block ?a) (block ?b) (block ?c) (block ?d) (block ?e) (block ?f))))"""


# -- 1. bounded inference ----------------------------------------------------------------------
def test_six_free_patterns_on_100_blocks_end_with_a_budget_error():
    """Six unconstrained block patterns on 100 blocks (1e12 rows): the default budget ends
    cycle 1 within seconds, with an error naming the concept, where it is, the budget and
    how to raise it."""
    inf = Inference(load_text(SIX, "six.lisp").concepts)
    with deadline(60), pytest.raises(InferenceBudgetError) as e:
        inf.infer(grid(100))
    msg = str(e.value)
    assert msg.startswith("six.lisp:2:3: ") and "concept (six ?a ?b ?c ?d ?e ?f)" in msg, msg
    assert f"more than {DEFAULT_BUDGET} join rows" in msg and "inference_budget" in msg, msg


@pytest.mark.parametrize("limit", [1000, 54321])
def test_budget_is_counted_not_timed(limit):
    """Running out is deterministic: the same budget stops at the same point, every time."""
    inf = Inference(load_text(SIX, "six.lisp").concepts, budget=limit)
    spent, msgs = set(), set()
    for _ in range(3):
        b = Budget(limit)
        with pytest.raises(InferenceBudgetError) as e:
            inf.infer(PerceptIndex(grid(20)), b)
        spent.add(b.spent)
        msgs.add(str(e.value))
    assert len(spent) == 1 and len(msgs) == 1 and f"more than {limit} join rows" in msgs.pop()
    assert limit < spent.pop() <= limit + 20 * 10  # stops at the first step past the limit


def test_agent_run_ends_with_the_budget_error():
    """Through the agent (AgentConfig.inference_budget): step 1 raises, naming the concept."""
    k = knowledge().merge(load_text(SIX, "six.lisp"))
    world = KinematicWorld(blocks(*[(-0.5 + 0.1 * (i % 10), -0.2 + 0.1 * (i // 10))
                                    for i in range(30)]))
    agent = Agent(k, parse_goal(T_GOAL), AgentConfig(inference_budget=100_000), BLOCKS)
    with pytest.raises(InferenceBudgetError, match=r"concept \(six .*more than 100000"):
        agent.step(world)
    with pytest.raises(ValueError, match="inference_budget must be a positive whole number"):
        AgentConfig(inference_budget=0)


def test_skill_matching_shares_the_budget():
    """A skill whose percepts join freely runs out too, and the error names the skill."""
    k = knowledge().merge(load_text("""(create-concepts
      ((done ?g) :percepts ((gripper ?g status done))))
    (create-skills
      ((done ?g) :percepts ((gripper ?g) (block ?a) (block ?b) (block ?c) (block ?d))
       :actions ((*grasp ?a ?g cube))))""", "skill.lisp"))
    world = KinematicWorld(blocks(*[(-0.5 + 0.1 * (i % 10), -0.2 + 0.1 * (i // 10))
                                    for i in range(30)]))
    agent = Agent(k, parse_goal("(done g-right)"), AgentConfig(inference_budget=200_000), BLOCKS)
    with pytest.raises(InferenceBudgetError, match=r"skill.lisp:4:7: .*skill \(done \?g\)"):
        agent.step(world)


@pytest.mark.parametrize("n", [100, 1000])
def test_shipped_knowledge_stays_far_below_the_default(n):
    """The shipped knowledge on n touching blocks (the most relations) spends under 1/20 of
    the default budget in a cycle."""
    inf = Inference(knowledge().concepts)
    b = Budget()
    inf.infer(PerceptIndex(grid(n)), b)
    assert 0 < b.spent * 20 < DEFAULT_BUDGET, b.spent


# -- 2. actions checked before the world is built ----------------------------------------------
FLY = """(create-skills
  ((holding ?g ?b) :percepts ((gripper ?g) (block ?b))
   :actions ((*grasp ?b ?g cube))))
(create-skills
  ((hand-empty ?g) :percepts ((gripper ?g) (block ?b))
   :actions ((*fly ?b))))"""


def test_action_uses_lists_names_and_places():
    k = parse_knowledge(FLY, "fly.lisp")
    assert [(n, str(p)) for n, p, _ in action_uses(k)] == [("*grasp", "fly.lisp:3:14"),
                                                          ("*fly", "fly.lisp:6:14")]


@pytest.mark.parametrize("world", ["kinematic", "mujoco"])
def test_unknown_action_names_the_action_the_place_and_the_registry(world):
    if world == "kinematic":
        names = KinematicWorld.action_names()
    else:
        names = pytest.importorskip("robot.world").MujocoWorld.action_names()
    assert set(names) == {"*grasp", "*release"}
    check_actions(knowledge(), names)  # the shipped knowledge: all known
    with pytest.raises(KnowledgeError) as e:
        check_actions(parse_knowledge(FLY, "fly.lisp"), names, f"sim={world}")
    assert str(e.value) == ("fly.lisp:6:14: unknown action '*fly' in skill (hand-empty ?g): "
                            f"sim={world} registers only *grasp, *release")


def test_unknown_action_refused_before_the_world_is_built(tmp_path, monkeypatch):
    """In a run: the error comes before any world is built and nothing is written."""
    from experiments import pipeline
    from tests.exp_helpers import compose_cfg

    extra = tmp_path / "fly.lisp"
    extra.write_text(FLY)
    files = [str(p) for p in DEFAULT] + [str(extra)]
    built = []
    monkeypatch.setattr(pipeline, "build_world", lambda *a: built.append(a))
    for sim in ("kinematic", "mujoco"):
        out = tmp_path / f"rec-{sim}"
        cfg = compose_cfg([f"sim={sim}", f"output_root={out}",
                           f"knowledge.files=[{','.join(files)}]"])
        with pytest.raises(KnowledgeError, match=rf"{extra}:6:14: unknown action '\*fly'"):
            pipeline.run(cfg)
        assert not out.exists() or not any(out.rglob("*"))
    assert built == []
    load_knowledge(files)  # the knowledge itself loads: only the world lacks the action


# -- 3. one definition of "on the table" -------------------------------------------------------
def _edge_points():
    """Block centres around the +x edge, the (+x, +y) and (-x, -y) corners: offsets [m] from
    the table top inset by half a block, inside, on and beyond both slacks."""
    from domains.blocks.layout import REST_SLACK, TABLE_SLACK

    ds = [-0.001, 0.0, TABLE_SLACK / 2, TABLE_SLACK, TABLE_SLACK + 1e-4,
          TABLE_SLACK + REST_SLACK / 2, TABLE_SLACK + REST_SLACK, TABLE_SLACK + REST_SLACK + 1e-4]
    for d in ds:
        yield 0.575 + d, 0.0
        yield 0.575 + d, 0.275 + d
        yield -0.575 - d, -0.275 - d


def _kin_try(x, y):
    """(grasp at (x, y) ok, put-down at (x, y) ok) in the kinematic world."""
    from domains.blocks.layout import BlockSpec, Layout
    from icarus.env import Action

    world = KinematicWorld(Layout("edge", (BlockSpec("b1", 0.0, 0.0),)))
    world.displace_block("b1", x, y)
    world.start(Action("*grasp", ("b1", "g-right", "cube")))
    grasp_ok = world.status().status.value == "succeeded"
    world.displace_block("b1", 0.0, 0.0)
    world.start(Action("*grasp", ("b1", "g-right", "cube")))
    world.start(Action("*release", ("b1", x, y, 0.775, "table")))
    return grasp_ok, world.status().status.value == "succeeded"


def test_validator_put_down_solver_and_grasp_agree_kinematic():
    """Kinematic world: what the validator accepts, the solver's placement test accepts and
    the put-down accepts are the same points; each can be grasped, and so can a block that
    came to rest up to REST_SLACK beyond; the agent's tolerance does not widen the solver's."""
    from domains.blocks.geometry import Scene
    from domains.blocks.layout import REST_SLACK, TABLE_SLACK, BlockSpec, Layout, LayoutError, validate

    pi = PerceptIndex(KinematicWorld(Layout("e", (BlockSpec("b1", 0.0, 0.0),))).percepts())
    for x, y in _edge_points():
        try:
            validate(Layout("one", (BlockSpec("b1", x, y),)))
            accepted = True
        except LayoutError as exc:
            accepted = False
            assert "off the table" in str(exc)
        grasp_ok, put_ok = _kin_try(x, y)
        for tol in (0.001, 0.005, 0.02):
            assert Scene(pi, tol).inside(x, y) == accepted, (x, y, tol)
        assert put_ok == accepted, (x, y)
        beyond = abs(abs(x) - 0.575) - 1e-9
        assert grasp_ok == (beyond <= TABLE_SLACK + REST_SLACK), (x, y)
        assert accepted == (beyond <= TABLE_SLACK), (x, y)


@pytest.mark.slow
def test_mujoco_checks_agree_and_edge_blocks_are_grasped():
    """MuJoCo: its grasp and put-down checks accept exactly what the kinematic world does (a
    block nudged 0.2 mm past the edge by contact used to be "off the table" at grasp); and,
    physically, a corner block is grasped, put down at the far corner 5 mm past the inset
    edge (which the validator accepts) and grasped again."""
    mj = pytest.importorskip("robot.world")
    from domains.blocks.layout import BlockSpec, Layout
    from icarus.env import Action, Status
    from robot import actions

    world = mj.MujocoWorld(Layout("edge", (BlockSpec("b1", -0.575, 0.275),
                                           BlockSpec("b2", 0.0, 0.0))))
    robot, lay = world.robot, world.layout
    for x, y in _edge_points():
        grasp_ok, put_ok = _kin_try(x, y)
        world.displace_block("b2", x, y)
        made = actions.grasp(robot, lay, ("b2", "g-right", "cube"))
        assert (not isinstance(made, str)) == grasp_ok, (x, y, made)
        robot.held = lambda: "b2"  # a put-down's checks, as if b2 were held
        made = actions.release(robot, lay, ("b2", x, y, lay.block_z(), "table"))
        del robot.held
        assert (not isinstance(made, str)) == put_ok, (x, y, made)
    world.displace_block("b2", 0.0, 0.0)

    def run(action):
        world.start(action)
        for _ in range(400):
            if world.status().status is not Status.ONGOING:
                break
            world.advance()
        return world.status()

    assert run(Action("*grasp", ("b1", "g-right", "cube"))).status is Status.SUCCEEDED
    st = run(Action("*release", ("b1", 0.58, -0.28, lay.block_z(), "table")))
    assert st.status is Status.SUCCEEDED, st.reason
    st = run(Action("*grasp", ("b1", "g-right", "cube")))
    assert st.status is Status.SUCCEEDED, st.reason


# -- 4. MuJoCo writes nothing outside the output folder; divergence is an error ------------------
@pytest.mark.slow
@pytest.mark.parametrize("timestep,settle", [(1.0, 0.3), (0.5, 5.0)])
def test_unstable_mujoco_is_an_error_and_writes_no_log(tmp_path, monkeypatch, timestep, settle):
    """A timestep far too large: a SimulationError (not an action failure, not a planning
    failure), whether MuJoCo warns (QACC) or a block silently falls through the table while
    settling; and no MUJOCO_LOG.TXT in the working directory."""
    mj = pytest.importorskip("robot.world")
    from domains.blocks.layout import BlockSpec, Layout
    from icarus.env import Action

    monkeypatch.chdir(tmp_path)
    lay = Layout("one", (BlockSpec("b1", 0.0, 0.0),))
    with pytest.raises(mj.SimulationError, match=r"unstable.*sim.timestep = "
                                                    rf"{timestep} s"):
        world = mj.MujocoWorld(lay, mj.MujocoConfig(timestep=timestep, settle_time=settle))
        world.start(Action("*grasp", ("b1", "g-right", "cube")))
        for _ in range(30):
            world.advance()
    assert list(tmp_path.iterdir()) == []
