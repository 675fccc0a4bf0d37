"""One run or a sweep: ``python experiments/run.py layout=partial_L [-m ...]``.

A thin Hydra shell around :func:`experiments.pipeline.run`; see conf/config.yaml. The
command line is checked first (:mod:`experiments.cliguard`: only the project's keys and a few
Hydra settings; user config files read as data by :mod:`experiments.userfiles`), and the
composed config once more against the schema (:mod:`experiments.schemacheck`).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

# Absolute imports: launcher subprocesses (joblib, submitit, ray) import this file again by
# name; they find the project as every process does, installed (``pip install -e .``, `make`).
from experiments import cliguard, entry, hydracompose, jobstate, schema, schemacheck, spec

# A sweep's jobs composed once per shape, and (joblib) the launcher's shared state unpickled
# once per worker; a worker imports this module to unpickle ``job``, so it installs them too.
if hydracompose.install():
    jobstate.install()

schema.register()


def _split_top(value: str) -> list[str]:
    """``(a ?x),(b ?y)`` -> ``["(a ?x)", "(b ?y)"]`` (commas outside parentheses)."""
    parts, depth, cur = [], 0, ""
    for ch in value:
        depth += (ch == "(") - (ch == ")")
        if ch == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
        else:
            cur += ch
    return [*parts, cur.strip()]


def quote_goal_overrides(argv: list[str]) -> list[str]:
    """``goal=(letter-l ?a ...)`` (what the shell passes for ``goal='(letter-l ?a ...)'``) is
    not valid Hydra override syntax: wrap such a value in Hydra quotes (each goal of a sweep
    ``goal='(a ...),(b ...)'`` separately). A value that does not start with ``(`` (already
    quoted, ``choice(...)``, an interpolation) is passed on unchanged. So is a world argument
    of a domain with a ``;`` (``domain.stacks='c a; b'``: towers), which Hydra cannot lex."""
    out = []
    for arg in argv:
        key, eq, value = arg.partition("=")
        bare = key.lstrip("+~")
        if eq and ((bare == "goal" and value.startswith("(")) or (
                bare.startswith("domain.") and ";" in value and value[:1] not in "'\"")):
            arg = f"{key}=" + ",".join(
                "'" + v.replace("'", "\\'") + "'" for v in _split_top(value)
            )
        out.append(arg)
    return out


GROUPS = cliguard.GROUPS
_LITERAL = re.compile(r"(?i)[+-]?(nan|inf|infinity|true|false|null|[0-9][0-9_]*(\.[0-9_]*)?"
                      r"([e][+-]?[0-9]+)?|\.[0-9]+)")


def quote_group_literals(argv: list[str]) -> list[str]:
    """``layout=nan`` or ``layout=1``: Hydra reads such an option as a number, bool or null
    and fails with a traceback; quote it so it is looked up as the option name."""
    out = []
    for arg in argv:
        key, eq, value = arg.partition("=")
        if eq and key.lstrip("+~") in GROUPS and "(" not in value:
            parts = value.split(",")
            if any(_LITERAL.fullmatch(v.strip()) for v in parts):
                arg = f"{key}=" + ",".join(
                    f"'{v.strip()}'" if _LITERAL.fullmatch(v.strip()) else v for v in parts)
        out.append(arg)
    return out


# conf/ as found by spec (the checkout or the installed package), for Hydra as for the rest.
@hydra.main(version_base="1.3", config_path=str(spec.CONF_DIR), config_name="config")
def job(cfg: DictConfig) -> dict | None:
    problems = composed_errors(cfg)
    if problems:
        return refuse_job(cfg, problems)
    return entry.hydra_job(cfg)


def composed_errors(cfg: DictConfig) -> list[str]:
    """The composed config against the schema once more (keys at any depth, values, and the
    limits that need effective values): what argv and user files could not show alone."""
    try:
        data = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    except Exception as exc:  # noqa: BLE001 - an interpolation that does not resolve
        return [f"config: {str(exc).splitlines()[0]}"]
    data.pop("hydra", None)
    return schemacheck.config_errors(_drop_missing(data))


def _drop_missing(data):
    """Without MISSING (``???``) values: the run reports those by name (make_spec)."""
    if isinstance(data, dict):
        return {k: _drop_missing(v) for k, v in data.items() if v != "???"}
    if isinstance(data, list):
        return [_drop_missing(v) for v in data]
    return data


def refuse_job(cfg: DictConfig, problems: list[str]) -> dict | None:
    """A single run prints the problems and exits 1 (nothing written); a sweep job records
    them as its failure and the sweep goes on."""
    try:
        multirun = HydraConfig.get().mode == RunMode.MULTIRUN
    except ValueError:
        multirun = False
    if not multirun:
        for p in problems:
            print(f"error: {p}", file=sys.stderr)
        sys.exit(1)
    out = Path(HydraConfig.get().runtime.output_dir)
    entry.failure_summary(cfg, out, spec.ConfigError(problems[0]))
    print(f"job failed: {out}: {problems[0]}", file=sys.stderr)
    return {"complete": False, "failure_reason": problems[0]}


def hydra_error_line(exc: BaseException) -> str:
    """Hydra's own error (an option that does not exist, an override it cannot parse) as one
    line: its first line, and the options it lists, comma-separated."""
    lines = [ln.strip() for ln in str(exc).strip().splitlines() if ln.strip()]
    first = lines[0] if lines else type(exc).__name__
    options, listing = [], False
    for ln in lines[1:]:
        if ln.startswith("Available options"):
            listing = True
        elif ln.startswith("Config search path"):
            listing = False
        elif listing:
            options.append(ln)
    return first + (f" (available: {', '.join(options)})" if options else "")


def run_main() -> None:
    """Hydra's composition errors are raised to here (HYDRA_FULL_ERROR) and printed as one
    ``error:`` line; a user who set HYDRA_FULL_ERROR gets Hydra's traceback as asked."""
    asked = "HYDRA_FULL_ERROR" in os.environ
    os.environ.setdefault("HYDRA_FULL_ERROR", "1")
    try:
        job()
    except (HydraException, OmegaConfBaseException) as exc:
        if asked:
            raise
        print(f"error: {hydra_error_line(exc)}", file=sys.stderr)
        sys.exit(1)


def main() -> None:
    """The command line (``icarus-run``, ``python experiments/run.py``): argv checked and
    quoted, then Hydra."""
    try:
        sys.argv[1:] = cliguard.check_argv(
            quote_group_literals(quote_goal_overrides(sys.argv[1:])))
    except cliguard.ArgvError as exc:
        for p in exc.problems:
            print(f"error: {p}", file=sys.stderr)
        sys.exit(1)
    run_main()


if __name__ == "__main__":
    # As the installed ``icarus-run`` does: the task function is then ``experiments.run.job``,
    # which a launcher's worker imports by name (this module, its composition installed)
    # instead of receiving a copy of the script's function.
    from experiments.run import main as installed_main

    installed_main()
