"""Knowledge files as hostile input: bounded in size and work (issue 11).

Non-regular files and files over the byte limit are refused before reading, with a
message that says what the path is; the reader's work is linear; numbers out of range
are load-time errors at file:line:column; the command line has a real ``--help``."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest

from icarus.errors import IcarusError, LocatedError, ParseError
from icarus.knowledge import DEFAULT_MAX_BYTES, load_knowledge, load_text, parse_file
from icarus.sexpr import read
from icarus.textfile import read_text_file
from tests.core_helpers import ROOT


def check(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "icarus", *args], cwd=ROOT, text=True,
                          capture_output=True, timeout=timeout)


def test_check_refuses_device_fifo_and_directory_at_once(tmp_path):
    """/dev/zero, a FIFO and a directory: one line each saying what the path is; no read
    (/dev/zero grew without bound, a FIFO blocked forever, a directory was "not found")."""
    fifo = tmp_path / "pipe.lisp"
    os.mkfifo(fifo)
    folder = tmp_path / "folder.lisp"
    folder.mkdir()
    r = check("check", "/dev/zero", str(fifo), str(folder), timeout=30)
    lines = r.stdout.strip().splitlines()
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert lines == [
        "/dev/zero:1:1: knowledge file is a character device, not a regular file",
        f"{fifo}:1:1: knowledge file is a FIFO (named pipe), not a regular file",
        f"{folder}:1:1: knowledge file is a directory, not a regular file",
    ]


def test_file_over_the_limit_is_refused_before_reading(tmp_path):
    """A 50 MB file (sparse: no byte of it is ever read) is refused at once by its size."""
    big = tmp_path / "big.lisp"
    with open(big, "wb") as f:
        f.truncate(50 * 1024 * 1024)
    t = time.process_time()
    with pytest.raises(LocatedError) as e:
        load_knowledge([big])
    assert time.process_time() - t < 0.5
    assert str(e.value) == (f"{big}:1:1: knowledge file is {50 * 1024 * 1024} bytes, over the "
                            f"limit of {DEFAULT_MAX_BYTES} bytes")


def test_limit_is_configurable(tmp_path):
    """``max_bytes`` (``check --max-bytes N``) moves the limit both ways."""
    f = tmp_path / "k.lisp"
    f.write_text("(create-concepts ((c ?x) :percepts ((o ?x)))) ; " + "x" * 200 + "\n")
    size = f.stat().st_size
    with pytest.raises(LocatedError, match=f"is {size} bytes, over the limit of 100 bytes"):
        parse_file(f, max_bytes=100)
    assert len(parse_file(f, max_bytes=size).concepts) == 1
    r = check("check", "--max-bytes", "100", str(f))
    assert r.returncode == 1 and "over the limit of 100 bytes" in r.stdout
    assert check("check", "--max-bytes", str(size), str(f)).returncode == 0
    r = check("check", "--max-bytes", "lots", str(f))
    assert r.returncode == 2 and "whole number of bytes" in r.stderr and "Traceback" not in r.stderr


def test_read_text_file_is_shared_and_names_the_file(tmp_path):
    """The bounded read other loaders use: its ``what`` and error class are the caller's."""
    class LayoutProblem(LocatedError):
        pass

    with pytest.raises(LayoutProblem, match="layout file is a directory"):
        read_text_file(tmp_path, "layout file", 10, LayoutProblem)
    (tmp_path / "a.yaml").write_bytes(b"\xff\xfe")
    with pytest.raises(LayoutProblem, match="not UTF-8 text"):
        read_text_file(tmp_path / "a.yaml", "layout file", 10, LayoutProblem)
    (tmp_path / "b.yaml").write_text("x: 1\n")
    assert read_text_file(tmp_path / "b.yaml", "layout file", 5) == "x: 1\n"


def _near_limit(unit: str) -> str:
    n = (DEFAULT_MAX_BYTES - 100) // len(unit)
    return "(create-concepts " + unit * n + ")"


@pytest.mark.parametrize("unit", [
    "a ",                                   # the most atoms per byte
    "(" * 10 + "b" + ")" * 10 + " ",        # the most lists per byte
    "((c ?x) :percepts ((o ?x v ?v)) :tests ((> ?v 1)))\n",  # valid clauses, fully parsed
])
def test_file_just_under_the_limit_is_read_in_about_a_second(unit):
    """Linear work: a file just under the limit is parsed or refused in about a second of
    CPU (the old reader took 11 s and 500 MB for 4 MB of atoms; 50 MB took 99 s)."""
    text = _near_limit(unit)
    assert len(text.encode()) <= DEFAULT_MAX_BYTES
    t = time.process_time()
    try:
        load_text(text, "near.lisp")
    except IcarusError as exc:
        assert str(exc).startswith("near.lisp:1:")
    assert time.process_time() - t < 4.0  # ~1 s alone; slack for a shared machine


@pytest.mark.parametrize("literal,what", [
    ("9" * 400, "integer 9999"),
    ("-" + "1" * 5000, "(5000 digits) is out of range"),
    ("9223372036854775808", "out of range"),
    ("1e999", "number 1e999 is out of range"),
    ("-1.5E400", "a real must be finite"),
    ("1" * 400 + ".0", "a real must be finite"),
])
def test_numbers_out_of_range_are_load_time_errors(literal, what):
    """A number no run can use is refused where it is written, not at run time."""
    text = f"(create-concepts\n ((c ?x) :percepts ((o ?x v ?v))\n   :tests ((> ?v {literal})))))"
    with pytest.raises(ParseError) as e:
        load_text(text, "n.lisp")
    assert str(e.value).startswith("n.lisp:3:18: ") and what in str(e.value)


def test_numbers_in_range_and_number_like_symbols():
    """The limits themselves read as numbers; Python-only spellings are symbols."""
    (f,) = read("(x 9223372036854775807 -9223372036854775807 1.5e308 .5 1. "
                "nan inf 1_000 1/2 +)")
    assert [a.value for a in f.items[1:]] == [
        2**63 - 1, -(2**63 - 1), 1.5e308, 0.5, 1.0, "nan", "inf", "1_000", "1/2", "+"]


def test_nesting_is_bounded_everywhere():
    """Deep lists are a ParseError at the place, never a RecursionError; expressions
    just under the bound load, compile and print back."""
    from icarus.interp import compile_expr
    from icarus.parser import parse_knowledge
    from icarus.terms import Var
    from icarus.unparse import unparse

    with pytest.raises(ParseError, match="nested more than 200 deep"):
        read("(a " * 100000)
    d = 194
    expr = "(+ " * d + "?v" + " 1)" * d
    k = load_text(f"(create-concepts ((c ?x) :percepts ((o ?x v ?v)) :tests ((> {expr} 1))))")
    assert compile_expr(k.concepts[0].tests[0])({Var("v"): 1}) is True
    assert parse_knowledge(unparse(k)) == k


def test_help_prints_usage_and_exits_0(tmp_path):
    """``--help`` and ``check --help`` print usage (``check --help`` read a file named
    ``--help``); no arguments is a usage error (2)."""
    for args in (["--help"], ["check", "--help"], ["check", "-h"]):
        r = check(*args)
        assert r.returncode == 0 and r.stdout.startswith("usage: python -m icarus"), args
        assert "check" in r.stdout
    r = check()
    assert r.returncode == 2 and "usage:" in r.stderr
    r = check("check", "--", "--help")  # a file really named --help
    assert r.returncode == 1 and r.stdout.startswith("--help:1:1: cannot read knowledge file")


def test_run_refuses_non_regular_knowledge_files(tmp_path):
    """run.py: a FIFO, a device, a directory or an oversized file in knowledge.files is one
    error line naming what the path is, before anything is read or written."""
    from tests.exp_helpers import run_cli

    fifo = tmp_path / "k.lisp"
    os.mkfifo(fifo)
    big = tmp_path / "big.lisp"
    big.write_bytes(b";" * (3 * 1024 * 1024))
    cases = {str(fifo): "a FIFO", "/dev/zero": "a character device", str(tmp_path): "a directory",
             str(big): "over"}
    for path, needle in cases.items():
        r = run_cli("experiments/run.py", "layout=partial_L", "sim=kinematic",
                    f"output_root={tmp_path / 'rec'}",
                    f"knowledge.files=[blocks.lisp,moves.lisp,letters.lisp,{path}]", timeout=60)
        lines = [x for x in r.stderr.splitlines() if x.strip()]
        assert r.returncode == 1 and len(lines) == 1 and lines[0].startswith("error:"), r.stderr
        assert needle in lines[0] and path in lines[0], lines[0]
    assert not (tmp_path / "rec").exists()
