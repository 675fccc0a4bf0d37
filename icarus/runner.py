"""Run an agent in a world, one cycle at a time; the caller consumes the records."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from .agent import Agent
from .env import Environment
from .events import EndCause
from .record import CycleRecord


def run_episode(agent: Agent, env: Environment, max_cycles: int) -> Iterator[CycleRecord]:
    """Yield each cycle's record; ``env.advance()`` between cycles. Stops when the agent is
    done or after ``max_cycles`` (then the agent ends unsuccessful, reason recorded)."""
    for _ in range(max_cycles):
        rec = agent.step(env)
        if agent.done:
            yield rec
            return
        if agent.cycle >= max_cycles:
            agent.stop(f"max_cycles ({max_cycles}) reached before the goal held",
                       EndCause.MAX_CYCLES)
            yield _with_end(rec, agent)
            return
        yield rec
        env.advance()


def _with_end(rec: CycleRecord, agent: Agent) -> CycleRecord:
    return replace(rec, done=True, success=False, failure_reason=agent.failure_reason)
