"""The immutable record of one cognitive cycle: what the recorders consume."""

from __future__ import annotations

if __name__ == "__main__":  # a library module, not a script
    raise SystemExit(f"error: {__file__} is a library module, not a script; "
                     "the commands: icarus, icarus-run, icarus-replay, icarus-compare")

from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class CycleRecord:
    cycle: int
    sim_time: float  # [s]
    percepts: tuple  # ((type, name, ((attr, value), ...)), ...)
    beliefs: tuple[str, ...]
    goal_stack: tuple[str, ...]  # bottom (the task's goal) first
    skill_path: tuple[dict, ...]  # top skill first: {"skill", "index", "bindings"}
    impasse: str | None
    actions: tuple[str, ...]
    action_status: dict
    events: tuple[dict, ...]
    learned: tuple[str, ...]
    moves: int
    problem_solving: bool
    done: bool
    success: bool | None
    failure_reason: str

    def to_json(self) -> dict:
        return {
            "cycle": self.cycle,
            "sim_time": self.sim_time,
            "percepts": [[t, n, {k: v for k, v in a}] for t, n, a in self.percepts],
            "beliefs": list(self.beliefs),
            "goal_stack": list(self.goal_stack),
            "skill_path": [dict(p) for p in self.skill_path],
            "impasse": self.impasse,
            "actions": list(self.actions),
            "action_status": dict(self.action_status),
            "events": [dict(e) for e in self.events],
            "learned": list(self.learned),
            "moves": self.moves,
            "problem_solving": self.problem_solving,
            "done": self.done,
            "success": self.success,
            "failure_reason": self.failure_reason,
        }
