"""One run or a sweep: ``python experiments/run.py layout=partial_L [-m ...]``.

A thin Hydra shell around :func:`experiments.pipeline.run`; see conf/config.yaml.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
# Launcher subprocesses (joblib, submitit) unpickle `experiments.*`: they need the root too.
os.environ["PYTHONPATH"] = os.pathsep.join(
    p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p
)

import hydra  # noqa: E402
from omegaconf import DictConfig  # noqa: E402

from experiments import entry, schema  # noqa: E402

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
    quoted, ``choice(...)``, an interpolation) is passed on unchanged."""
    out = []
    for arg in argv:
        key, eq, value = arg.partition("=")
        if eq and key.lstrip("+~") == "goal" and value.startswith("("):
            arg = f"{key}=" + ",".join(
                "'" + v.replace("'", "\\'") + "'" for v in _split_top(value)
            )
        out.append(arg)
    return out


GROUPS = ("layout", "solver", "sim", "knowledge", "recording")
LAYOUT_STAGE = ROOT / "recordings" / ".layouts"  # staged copies of layouts given by path


def layout_paths(argv: list[str]) -> list[str]:
    """``layout=/some/dir/mine.yaml`` (a path, not a group option): stage the file as the
    group option ``mine`` of a search-path folder and rewrite the arguments to use it.
    The layout's content, not its path, is what is recorded and hashed."""
    import hashlib
    import json

    out, dirs, origins = [], [], {}
    for arg in argv:
        key, eq, value = arg.partition("=")
        parts = [x.strip() for x in value.split(",")]
        if eq and key.lstrip("+~") == "layout" and any(v.endswith((".yaml", ".yml")) for v in parts):
            names = []
            for v in parts:
                if not v.endswith((".yaml", ".yml")):
                    names.append(v)  # a group option, as usual
                    continue
                src = Path(v).expanduser().resolve()
                if not src.is_file():
                    print(f"error: layout file {v}: not found", file=sys.stderr)
                    sys.exit(1)
                data = src.read_bytes()
                stage = LAYOUT_STAGE / hashlib.sha256(data + str(src).encode()).hexdigest()[:12]
                (stage / "layout").mkdir(parents=True, exist_ok=True)
                target = stage / "layout" / f"{src.stem}.yaml"
                if not target.is_file() or target.read_bytes() != data:
                    target.write_bytes(data)
                dirs.append(stage)
                origins[str(target)] = str(src)
                names.append(src.stem)
            arg = f"{key}={','.join(names)}"
        out.append(arg)
    if dirs:
        extra = ",".join(f"file://{d}" for d in dirs)
        for i, arg in enumerate(out):
            if arg.startswith("hydra.searchpath=["):
                out[i] = arg.rstrip("]") + ("," if arg != "hydra.searchpath=[]" else "") + extra + "]"
                break
        else:
            out.append(f"hydra.searchpath=[{extra}]")
        os.environ["ICARUS_LAYOUT_ORIGINS"] = json.dumps(origins, sort_keys=True)
    return out


def selected_files(argv: list[str]) -> list[tuple[str, Path]]:
    """The config files this command line selects: ``("", config.yaml)`` of each config
    dir, then ``(group, <dir>/<group>/<option>.yaml)`` for every group option chosen."""
    import re

    import yaml

    dirs = [ROOT / "conf"]
    for arg in argv:
        if arg.startswith("hydra.searchpath="):
            dirs += [Path(p) for p in re.findall(r"file://([^,\]\s'\"]+)", arg)]
    chosen: dict[str, list[str]] = {}
    try:
        for d in yaml.safe_load((ROOT / "conf" / "config.yaml").read_text())["defaults"]:
            if isinstance(d, dict):
                for g, o in d.items():
                    if g in GROUPS:
                        chosen[g] = [str(o)]
    except (OSError, yaml.YAMLError, KeyError, TypeError):
        pass
    for arg in argv:
        key, eq, value = arg.partition("=")
        if eq and key.lstrip("+~") in GROUPS:
            chosen[key.lstrip("+~")] = [v.strip().strip("'\"") for v in value.split(",")
                                        if v.strip()]
    files = [("", d / "config.yaml") for d in dirs]
    files += [(g, d / g / f"{o}.yaml") for g, opts in chosen.items() for o in opts for d in dirs]
    return files


def yaml_errors(argv: list[str]) -> list[str]:
    """YAML syntax errors in the config files this command line selects (Hydra would
    report them as a traceback): ``file:line:col: problem`` each; then, in the layout
    files, blocks whose x or y is not a number (Hydra would report those without naming
    the block)."""
    import yaml

    errors = []
    for group, f in selected_files(argv):
        try:
            text = f.read_text()
        except OSError:
            continue
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f"{f}:{mark.line + 1}:{mark.column + 1}" if mark else str(f)
            what = getattr(exc, "problem", None) or str(exc)
            context = getattr(exc, "context", None)
            errors.append(f"{where}: invalid YAML: {what}" + (f" ({context})" if context else ""))
            continue
        if group == "layout":
            errors += layout_value_errors(data, _origin(f))
    return errors


def _origin(f: Path) -> str:
    """A staged layout (``layout=/abs/file.yaml``) is named by its original path."""
    import json

    return json.loads(os.environ.get("ICARUS_LAYOUT_ORIGINS", "{}")).get(str(f), str(f))


def layout_value_errors(data, source: str) -> list[str]:
    """``layout file F: block NAME (blocks[i]): x must be a number [m], got 'abc'`` for the
    first block entry that is not a mapping, lacks a coordinate or has one that is not a
    number (NaN is a number here: the layout's own validation rejects it by name)."""
    blocks = data.get("blocks") if isinstance(data, dict) else None
    if not isinstance(blocks, list):
        return []
    for i, b in enumerate(blocks):
        if not isinstance(b, dict):
            return [f"layout file {source}: blocks[{i}]: expected a mapping "
                    f"{{name: ..., x: ..., y: ...}}, got {b!r}"]
        label = f"block {b['name']} (blocks[{i}])" if "name" in b else f"blocks[{i}]"
        for axis in ("x", "y"):
            if axis not in b:
                named = f" for block {b['name']}" if "name" in b else ""
                return [f"layout file {source}: blocks[{i}].{axis}: missing value{named} "
                        "(every block needs x and y [m])"]
            v = b[axis]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                return [f"layout file {source}: {label}: {axis} must be a number [m], "
                        f"got {v!r}"]
    return []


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


_HYDRA_SPECIAL = {"_target_", "_args_", "_partial_", "_convert_", "_recursive_"}


def instantiation_errors(argv: list[str]) -> list[str]:
    """An override setting ``_target_`` (or another key of Hydra's ``instantiate``) is
    refused: no config imports classes or calls functions by name, and a command line must
    not add one (``+hydra.callbacks.x._target_=os.system`` would be called by Hydra)."""
    out = []
    for arg in argv:
        key, eq, _ = arg.partition("=")
        if eq and _HYDRA_SPECIAL & set(key.lstrip("+~").split(".")):
            out.append(f"override {arg!r}: keys {', '.join(sorted(_HYDRA_SPECIAL))} are not "
                       "allowed (configs never name classes or functions to call)")
    return out


@hydra.main(version_base="1.3", config_path="../conf", config_name="config")
def main(cfg: DictConfig) -> dict | None:
    return entry.hydra_job(cfg)


if __name__ == "__main__":
    sys.argv[1:] = layout_paths(quote_group_literals(quote_goal_overrides(sys.argv[1:])))
    problems = instantiation_errors(sys.argv[1:]) or yaml_errors(sys.argv[1:])
    if problems:
        for p in problems:
            print(f"error: {p}", file=sys.stderr)
        sys.exit(1)
    main()
