"""What a symbolic world of ours shares: actions that finish at once, one cycle per step."""

from __future__ import annotations

from icarus.env import Action, ActionStatus, Status


class StepWorld:
    """The status and clock half of :class:`icarus.env.Environment` for a world whose
    actions complete when started: a subclass sets ``cycle_time`` and calls
    :meth:`_finished` from its ``start`` with the reason an action failed ("" if it
    succeeded); ``moves`` counts the actions that succeeded."""

    cycle_time: float = 1.0  # [s] of simulated time per cognitive cycle
    moves: int = 0
    _status: ActionStatus = ActionStatus(None, Status.IDLE)
    _steps: int = 0

    def _finished(self, action: Action, reason: str) -> None:
        if not reason:
            self.moves += 1
        self._status = ActionStatus(action, Status.FAILED if reason else Status.SUCCEEDED,
                                    reason)

    def status(self) -> ActionStatus:
        return self._status

    def advance(self) -> None:
        self._steps += 1

    @property
    def sim_time(self) -> float:
        return self._steps * self.cycle_time
