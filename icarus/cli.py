"""``python -m icarus run``: run knowledge in a world written to :class:`icarus.env.Environment`.

The world is ``MODULE:CLASS``, built as ``CLASS(**world_args)``. The module is imported by
name: it is the user's own Python code, run as such by design (the knowledge files, the goal
and the world arguments are data and are checked as such). Every refused input and every
exception the world raises is one ``error: ...`` line (exit status 1), never a traceback.
Output: the run's summary as JSON on stdout; with ``--record DIR`` also ``DIR/summary.json``
and ``DIR/learned_skills.lisp`` (nothing else is written).
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import re
import sys
from pathlib import Path

import icarus.scripts  # noqa: F401 - run as a file: one line, not a traceback

from . import strategies
from .agent import Agent, AgentConfig, SolverConfig
from .env import Environment
from .errors import IcarusError
from .events import EndCause, EventKind
from .execute import check_actions
from .knowledge import DEFAULT_MAX_BYTES, check_knowledge, load_knowledge, parse_goals
from .runner import run_episode
from .terms import Knowledge
from .unparse import skill_text

MAX_CYCLES = 1_000_000
DEFAULT_CYCLES = 1000
MAX_GOAL_CHARS = 10_000
MAX_WORLD_ARGS = 64
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]{0,63}")
_MODULE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*")
RECORD_FILES = ("summary.json", "learned_skills.lisp")


class RunError(Exception):
    """A refused input or a failing world: the message is the ``error:`` line."""


def add_run_parser(verbs) -> None:
    """The ``run`` subcommand, on the subparsers of ``python -m icarus``."""
    run = verbs.add_parser(
        "run", help="run knowledge files in a world (MODULE:CLASS)",
        description="Run ICARUS knowledge (either dialect) in a world and print the run's "
        "summary as JSON: success, end, end_cause, cycles, problem_solving_cycles, the "
        "actions issued in order, the learned skills and each top-level goal's status. "
        "Exit status 0 when the goals were achieved, 1 otherwise or on bad input.",
        epilog="The world module is imported by name and runs as ordinary Python code: "
        "name only code you trust. It must define CLASS implementing icarus.env.Environment "
        "(percepts(), start(action), status(), advance(), sim_time).",
    )
    run.add_argument("files", nargs="+", metavar="KNOWLEDGE.lisp",
                     help="knowledge files, merged in order")
    run.add_argument("--world", required=True, metavar="MODULE:CLASS",
                     help="the world class, e.g. domains.hanoi.world:HanoiWorld")
    run.add_argument("--world-arg", action="append", default=[], metavar="KEY=VALUE",
                     help="a keyword argument of CLASS (repeatable); a VALUE that reads as "
                     "an int or a float is passed as a number, otherwise as a string")
    run.add_argument("--goal", metavar="TEXT",
                     help="one literal '(tower disk3 pegc)' or a list as in create-problems "
                     "'((on a b) (on b c))', '((not (on ?any a)))'; default: the knowledge's "
                     "create-goals, else its create-problems in order")
    run.add_argument("--solver", default="extended", metavar="NAME",
                     help="problem-solver variant: a registered strategy (icarus.strategies): "
                     "original, extended, or one the world's own package registers (such as "
                     "optimal); default extended")
    run.add_argument("--max-cycles", type=_cycles, default=DEFAULT_CYCLES, metavar="N",
                     help=f"stop after N cognitive cycles (1..{MAX_CYCLES}, default "
                     f"{DEFAULT_CYCLES})")
    run.add_argument("--record", metavar="DIR",
                     help="also write DIR/summary.json and DIR/learned_skills.lisp")
    run.add_argument("--max-bytes", type=int, default=DEFAULT_MAX_BYTES, metavar="N",
                     help=f"refuse knowledge files larger than N bytes (default "
                     f"{DEFAULT_MAX_BYTES})")
    run.set_defaults(run=main_run)
    run.error = _usage_error  # bad input to run is exit status 1 and one error line


def _usage_error(message: str):
    print(f"error: python -m icarus run: {_one_line(message)} (see run --help)", file=sys.stderr)
    sys.exit(1)


def _cycles(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 1 <= n <= MAX_CYCLES:
        raise argparse.ArgumentTypeError(f"expected 1..{MAX_CYCLES}, got {n}")
    return n


def main_run(args: argparse.Namespace) -> int:
    try:
        summary, learned = run(args)
    except (RunError, IcarusError) as exc:
        print(f"error: {_one_line(str(exc))}", file=sys.stderr)
        return 1
    print(json.dumps(summary, indent=2))
    if args.record:
        try:
            write_record(args.record, summary, learned)
        except RunError as exc:
            print(f"error: {_one_line(str(exc))}", file=sys.stderr)
            return 1
    return 0 if summary["success"] else 1


def run(args: argparse.Namespace) -> tuple[dict, str]:
    """Load, build, run: (the summary, the learned skills' text)."""
    if args.max_bytes < 0:
        raise RunError(f"--max-bytes: expected a number of bytes >= 0, got {args.max_bytes}")
    if args.record:
        _check_record_dir(args.record)
    k = load_knowledge(args.files, args.max_bytes)
    cls = world_class(args.world)  # (its package may register solver variants)
    if args.solver not in strategies.registered():
        raise RunError(f"--solver: invalid choice {args.solver!r} (registered: "
                       f"{', '.join(strategies.registered())})")
    kwargs = world_args(args.world_arg)
    goals = _goals(args.goal, k) if args.goal is not None else None
    if goals is None and not (k.goals or k.problems):
        raise RunError("no goal: pass --goal, or state create-goals or create-problems in "
                       "the knowledge")
    if callable(getattr(cls, "action_names", None)):
        check_actions(k, _world_call(cls.action_names, args.world, "action_names()"),
                      args.world)
    world = _world_call(lambda: cls(**kwargs), args.world, "building the world")
    if not isinstance(world, Environment):
        raise RunError(f"{args.world} does not implement icarus.env.Environment (percepts, "
                       "start, status, advance, sim_time)")
    agent = Agent(k, goals, AgentConfig(SolverConfig(args.solver)))
    actions, succeeded, cycles = [], 0, 0
    records = run_episode(agent, world, args.max_cycles)
    while True:
        rec = _world_call(lambda: next(records, None), args.world, "the run")
        if rec is None:
            break
        cycles = rec.cycle
        actions += rec.actions
        succeeded += sum(1 for e in rec.events if e.kind is EventKind.ACTION_SUCCEEDED)
    cause = agent.end_cause or EndCause.MAX_CYCLES  # the runner sets it when cycles run out
    end, cause = cause.end, cause.value
    summary = {
        "success": bool(agent.success), "end": end, "end_cause": cause,
        "failure_reason": agent.failure_reason, "cycles": cycles,
        "problem_solving_cycles": agent.problem_solving_cycles,
        "actions": actions, "actions_succeeded": succeeded,
        "learned_skills": [skill_text(s) for s in agent.learned_skills],
        "goals": [{"goal": g, "holds": ok} for g, ok in agent.goal_status],
        "knowledge": [str(f) for f in args.files], "world": args.world,
        "world_args": kwargs, "solver": args.solver,
    }
    return summary, agent.learned_skills_text()


def _goals(text: str, k: Knowledge):
    if len(text) > MAX_GOAL_CHARS:
        raise RunError(f"--goal: at most {MAX_GOAL_CHARS} characters, got {len(text)}")
    goals = parse_goals(text, "--goal")
    check_knowledge(Knowledge(k.concepts, k.skills, problems=(goals,)))
    return goals


def world_class(spec: str):
    """The class ``MODULE:CLASS`` names (the module imported: the user's code)."""
    module, sep, name = spec.partition(":")
    if not sep or not _MODULE.fullmatch(module) or not _IDENT.fullmatch(name):
        raise RunError(f"--world: expected MODULE:CLASS (e.g. domains.hanoi.world:HanoiWorld), "
                       f"got {spec!r}")
    try:
        mod = importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise RunError(f"--world: no module named {exc.name or module!r} "
                       f"(importing {module!r})") from None
    except Exception as exc:  # the user's module failed while it was imported
        raise RunError(f"--world: importing {module!r} raised {type(exc).__name__}: "
                       f"{exc}") from None
    cls = getattr(mod, name, None)
    if not isinstance(cls, type):
        raise RunError(f"--world: module {module!r} has no class {name!r}")
    return cls


def world_args(items: list[str]) -> dict:
    """``KEY=VALUE`` pairs as keyword arguments: an int or a finite float where the value
    reads as one, the string otherwise."""
    if len(items) > MAX_WORLD_ARGS:
        raise RunError(f"--world-arg: at most {MAX_WORLD_ARGS}, got {len(items)}")
    out: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not _IDENT.fullmatch(key):
            raise RunError(f"--world-arg: expected KEY=VALUE with KEY a Python identifier, "
                           f"got {item[:80]!r}")
        if key in out:
            raise RunError(f"--world-arg: {key} given twice")
        out[key] = _value(value)
    return out


def _value(text: str):
    try:
        return int(text)
    except ValueError:
        pass
    try:
        x = float(text)
    except ValueError:
        return text
    return x if math.isfinite(x) else text


def _world_call(fn, world: str, what: str):
    """Call the world's code: any exception it raises becomes one error line."""
    try:
        return fn()
    except IcarusError:
        raise
    except Exception as exc:
        raise RunError(f"{world}: {what} raised {type(exc).__name__}: {exc}") from None


def _check_record_dir(path: str) -> None:
    p = Path(path)
    if p.is_symlink() or (p.exists() and not p.is_dir()):
        raise RunError(f"--record: {path} is not a directory")
    for name in RECORD_FILES:
        f = p / name
        if f.is_symlink() or (f.exists() and not f.is_file()):
            raise RunError(f"--record: {f} exists and is not a regular file")


def write_record(path: str, summary: dict, learned: str) -> None:
    """``summary.json`` and ``learned_skills.lisp`` in ``path`` (created if missing, with
    its parents); no symlink followed."""
    _check_record_dir(path)
    try:
        os.makedirs(path, exist_ok=True)
        for name, text in zip(RECORD_FILES, (json.dumps(summary, indent=2) + "\n", learned),
                              strict=True):
            fd = os.open(os.path.join(path, name),
                         os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0),
                         0o644)
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(text)
    except OSError as exc:
        raise RunError(f"--record: cannot write {path}: {exc.strerror}") from None


def _one_line(text: str) -> str:
    return " ".join(text.split())
