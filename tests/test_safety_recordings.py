"""Safety of recordings: damage is found and located, no tool writes over its input, no
traceback on hostile recordings (issue 11). Damage of several kinds at several offsets."""

from __future__ import annotations

import json
import os
import random
import resource
import shutil
import signal
import subprocess

import pytest

from experiments import mcapio, replay
from tests.exp_helpers import PY, ROOT, cli_env, execute, run_cli, run_clis

KIN = ["sim=kinematic", "layout=partial_L", "recording.rrd=false"]


def _records(data: bytes):
    """(opcode, start, end) of each top-level MCAP record (test-side, independent of the
    code under test)."""
    p = 8
    while p + 9 <= len(data) - 8:
        end = p + 9 + int.from_bytes(data[p + 1:p + 9], "little")
        yield data[p], p, end
        p = end


def metadata_spans(data: bytes) -> dict[str, tuple[int, int]]:
    out = {}
    for op, s, e in _records(data):
        if op == 0x0C:
            n = int.from_bytes(data[s + 9:s + 13], "little")
            out.setdefault(data[s + 13:s + 13 + n].decode(), (s, e))
    return out


def record_at(data: bytes, offset: int):
    return next(((s, e, op) for op, s, e in _records(data) if s <= offset < e), None)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """partial_L kinematic, recorded as run.py writes it (zstd) and uncompressed with small
    chunks (every chunk byte under a CRC)."""
    base = tmp_path_factory.mktemp("safety")
    out = {}
    for label, extra in (("zstd", []), ("none", ["recording.compression=none",
                                                 "recording.chunk_size=2048"])):
        execute(base / label, [*KIN, *extra])
        out[label] = base / label
    return out


def _write(tmp_path, name, data):
    f = tmp_path / name
    f.write_bytes(bytes(data))
    return f


def _one_error(r, needle=""):
    assert "Traceback" not in r.stdout + r.stderr, r.stderr
    err = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(err) == 1, (r.stdout[-300:], r.stderr)
    assert needle in err[0], err[0]
    return err[0]


APPENDS = {"text": b"some text appended\n", "nul": b"\0" * 100, "one": b"\x01",
           "random": bytes(random.Random(4).randrange(256) for _ in range(333))}


@pytest.mark.parametrize("label", ["zstd", "none"])
@pytest.mark.parametrize("kind", [*APPENDS, "doubled"])
def test_appended_bytes_are_damage_located(runs, tmp_path, label, kind):
    """Garbage after the closing magic: damaged, not cut, located at the original's end."""
    data = (runs[label] / "run.mcap").read_bytes()
    extra = data if kind == "doubled" else APPENDS[kind]
    rec = mcapio.read(_write(tmp_path, "x.mcap", data + extra))
    assert rec.truncated and not rec.cut
    assert f"{len(extra)} bytes of trailing data after the closing magic (bytes {len(data)}.." \
        in rec.error, rec.error
    assert len(rec.messages) == len(mcapio.read(runs[label] / "run.mcap").messages)


@pytest.mark.parametrize("where", [0.05, 0.37, 0.6, 0.93, -40, -29, -8, -1])
def test_a_cut_file_says_truncated_and_the_footer_is_missing(runs, tmp_path, where):
    data = (runs["zstd"] / "run.mcap").read_bytes()
    n = int(len(data) * where) if where > 0 else len(data) + where
    rec = mcapio.read(_write(tmp_path, "cut.mcap", data[:n]))
    assert rec.truncated and rec.cut and rec.cut_offset == n
    assert rec.error.startswith(f"truncated at byte {n} (file is {n} bytes; the footer is "), \
        rec.error


def _covered_offsets(data: bytes) -> list[int]:
    """Offsets outside the header and metadata records (which MCAP stores without CRC)."""
    spans = list(metadata_spans(data).values())
    head = record_at(data, 8)
    return [o for o in range(len(data)) if not any(s <= o < e for s, e in spans)
            and not head[0] <= o < head[1]]


def test_every_flip_under_a_crc_or_index_is_damage_never_truncated(runs, tmp_path):
    """Uncompressed recording: a flip of any sampled byte outside the header and metadata
    (chunks, message indexes, data end, the whole summary section, footer, magic) is found
    by the file check alone, with its record, and never called truncated."""
    data = (runs["none"] / "run.mcap").read_bytes()
    offsets = _covered_offsets(data)
    rng = random.Random(11)
    for o in rng.sample(offsets, 300) + list(range(len(data) - 300, len(data))):
        b = bytearray(data)
        b[o] ^= 1 << rng.randrange(8)
        rec = mcapio.read(_write(tmp_path, "f.mcap", b))
        assert rec.truncated, o
        assert "truncated" not in rec.error and not rec.cut, (o, rec.error)


def test_summary_section_flips_name_the_summary_record(runs, tmp_path):
    data = (runs["zstd"] / "run.mcap").read_bytes()
    start = int.from_bytes(data[-8 - 20:-8 - 12], "little")  # footer.summary_start
    names = ("chunk index", "statistics", "summary offset", "metadata index", "schema record",
             "channel record", "footer", "closing magic", "in the summary section")
    for o in range(start, len(data), 37):
        b = bytearray(data)
        b[o] ^= 0x10
        rec = mcapio.read(_write(tmp_path, "s.mcap", b))
        assert rec.truncated and not rec.cut, o
        assert any(n in rec.error for n in names) and "at byte" in rec.error, (o, rec.error)


def test_a_damaged_length_in_a_full_file_is_not_truncation(runs, tmp_path):
    data = bytearray((runs["zstd"] / "run.mcap").read_bytes())
    p = 8  # header, then walk to the first chunk
    while data[p] != 0x06:
        p += 9 + int.from_bytes(data[p + 1:p + 9], "little")
    data[p + 1:p + 9] = (1 << 40).to_bytes(8, "little")
    rec = mcapio.read(_write(tmp_path, "len.mcap", data))
    assert "damaged length" in rec.error and "truncated" not in rec.error, rec.error
    assert f"at bytes {p}.." in rec.error


def _verdict(path):
    try:
        n, line = replay.verify(path)
    except mcapio.RecordingError as exc:
        return "damage", str(exc)
    if line is None:
        return "identical", ""
    return ("damage" if line.startswith("error:") else "divergence"), line


def _flip_campaign(src, tmp_path, count, seed):
    data = src.read_bytes()
    rng = random.Random(seed)
    seen = {}
    for _ in range(count):
        b = bytearray(data)
        o = rng.randrange(len(b))
        b[o] = (b[o] + rng.randrange(1, 256)) % 256
        kind, line = _verdict(_write(tmp_path, "v.mcap", b))
        assert kind != "identical", o
        assert "truncated" not in line and "hashing changed" not in line, (o, line)
        seen[kind] = seen.get(kind, 0) + 1
    return seen


def test_verify_never_calls_a_flipped_file_identical(runs, tmp_path):
    """40 random single-byte changes anywhere (metadata and header too): each is damage or
    a divergence, never identical, never truncated."""
    seen = _flip_campaign(runs["zstd"] / "run.mcap", tmp_path, 40, 5)
    assert seen.get("damage", 0) > 0


@pytest.mark.slow
def test_verify_200_random_flips(runs, tmp_path):
    seen = _flip_campaign(runs["zstd"] / "run.mcap", tmp_path, 200, 2026)
    assert sum(seen.values()) == 200


def test_verify_header_and_metadata_value_flips(runs, tmp_path):
    """Bytes no CRC covers: the header's library string, a result value, a knowledge text, a
    config value. Located; a hash mismatch from damage never blames hashing."""
    data = (runs["zstd"] / "run.mcap").read_bytes()
    spans = metadata_spans(data)

    def edit(at, new):
        b = bytearray(data)
        b[at:at + len(new)] = new
        return _write(tmp_path, "m.mcap", b)

    kind, line = _verdict(edit(30, b"Z"))
    assert kind == "divergence" and "header record" in line and "at byte 30" in line, line
    s, e = spans["icarus.result"]
    i = data.index(b'"moves"', s, e) if b'"moves"' in data[s:e] else data.index(b"moves", s, e)
    kind, line = _verdict(edit(data.index(b"3", i, e), b"4"))
    assert kind == "divergence" and "icarus.result" in line, line
    s, e = spans["icarus.knowledge"]
    at = data.index(b"(", s + 200, e)
    kind, line = _verdict(edit(at, b"["))
    assert kind == "damage" and "icarus.knowledge metadata record" in line, line
    assert "damaged" in line and "hashing" not in line, line
    s, e = spans["icarus.config"]
    at = data.index(b'"max_cycles":', s, e) + len(b'"max_cycles":')
    kind, line = _verdict(edit(at, b"7" if data[at:at + 1] != b"7" else b"8"))
    assert kind == "damage" and "icarus.config" in line and "hashing changed" not in line, line


def test_verify_command_line_on_damaged_files(runs, tmp_path):
    data = (runs["zstd"] / "run.mcap").read_bytes()
    files = {"text": data + b"hello\n", "double": data * 2, "nul": data + b"\0" * 64,
             "cut": data[:len(data) // 2]}
    paths = {k: _write(tmp_path, f"{k}.mcap", v) for k, v in files.items()}
    results = run_clis([["experiments/replay.py", str(p), "--verify"] for p in paths.values()])
    for (k, p), r in zip(paths.items(), results, strict=True):
        assert r.returncode == 1 and "identical" not in r.stdout, (k, r.stdout)
        line = _one_error(r, f"error: {p}: ")
        assert ("truncated at byte" in line) == (k == "cut"), line
        if k != "cut":
            assert f"trailing data after the closing magic (bytes {len(data)}.." in line


# -- recover ---------------------------------------------------------------------------------
def test_recover_says_what_it_kept_and_never_writes_over_its_input(runs, tmp_path):
    data = (runs["zstd"] / "run.mcap").read_bytes()
    a = _write(tmp_path, "a.mcap", data[: len(data) * 2 // 3])
    os.link(a, tmp_path / "hard.mcap")
    (tmp_path / "sym.mcap").symlink_to(a)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "dot.mcap").symlink_to("../a.mcap")
    tiny = _write(tmp_path, "tiny.mcap", data[:300])
    jobs = [[a, tmp_path / "b.mcap"], [a, a], [a, tmp_path / "hard.mcap"],
            [a, tmp_path / "sym.mcap"], [a, tmp_path / "sub" / "dot.mcap"],
            [tiny, tmp_path / "zero.mcap"]]
    res = run_clis([["experiments/recover.py", str(x), str(y)] for x, y in jobs])
    k = mcapio.read(a).last_cycle()
    assert res[0].returncode == 0 and "recovered, " in res[0].stdout
    assert f"messages, ends after cycle {k}" in res[0].stdout, res[0].stdout
    for r in res[1:5]:
        assert r.returncode == 1
        _one_error(r, "same file")
    assert a.read_bytes() == data[: len(data) * 2 // 3]
    assert res[5].returncode == 0 and "recovered, 0 messages, ends before the first cycle" in \
        res[5].stdout
    (shown,) = run_clis([["experiments/replay.py", str(tmp_path / "zero.mcap")]])
    assert "complete" not in shown.stdout.replace("incomplete", ""), shown.stdout
    assert "recovered, 0 messages" in shown.stdout
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def _limited(limit):
    def pre():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return pre


def _run_limited(args, limit, timeout=90):
    return subprocess.run([PY, *args], cwd=ROOT, env=cli_env(), capture_output=True, text=True,
                          timeout=timeout, preexec_fn=_limited(limit))


def test_a_failed_write_leaves_the_old_file(runs, tmp_path):
    """recover.py and replay.py --rrd under a file-size limit (disk full): one error line
    naming the file, the old output intact, no temporary file left, no hang."""
    src = runs["zstd"] / "run.mcap"
    old = _write(tmp_path, "out.mcap", b"the good old file")
    r = _run_limited(["experiments/recover.py", str(src), str(old)], 4096)
    assert r.returncode == 1
    _one_error(r, f"error: {old}: cannot be written")
    old_rrd = _write(tmp_path, "out.rrd", b"old rrd")
    r = _run_limited(["experiments/replay.py", str(src), "--rrd", str(old_rrd)], 32768)
    assert r.returncode == 1
    _one_error(r, f"error: {old_rrd}: cannot be written (File too large)")
    assert old.read_bytes() == b"the good old file" and old_rrd.read_bytes() == b"old rrd"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.mcap", "out.rrd"]


# -- replay: outputs and inputs that are not files -----------------------------------------
def test_replay_outputs_refused_with_one_line(runs, tmp_path):
    src = tmp_path / "run.mcap"
    shutil.copy(runs["zstd"] / "run.mcap", src)
    before = src.read_bytes()
    os.link(src, tmp_path / "link.mcap")
    (tmp_path / "dir").mkdir()
    cases = [
        (["--rrd", str(src)], "same file"), (["--rrd", str(tmp_path / "link.mcap")], "same file"),
        (["--rrd", str(tmp_path / "dir")], "is a directory"),
        (["--rrd", str(tmp_path / "missing" / "x.rrd")], "does not exist"),
        (["--rrd", "/proc/icarus-test.rrd"], "cannot be written"),
        (["--render", "1", str(src)], "same file"),
        (["--render", "1", str(tmp_path / "o.png"), "--size", "0", "0"], "each side must be"),
        (["--render", "1", str(tmp_path / "o.png"), "--size", "-5", "9"], "each side must be"),
        (["--render", "1", str(tmp_path / "o.png"), "--size", "100000", "100000"],
         "each side must be"),
    ]
    res = run_clis([["experiments/replay.py", str(src), *a] for a, _ in cases])
    for (a, needle), r in zip(cases, res, strict=True):
        assert r.returncode == 1, (a, r.stderr)
        _one_error(r, needle)
    assert src.read_bytes() == before
    r = run_cli("experiments/replay.py", str(src), "--render", "x", "o.png")
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_replay_on_a_directory_fifo_or_device(tmp_path):
    fifo = tmp_path / "fifo.mcap"
    os.mkfifo(fifo)
    cases = [(tmp_path, "a directory"), (fifo, "a FIFO"), ("/dev/null", "a character device"),
             (tmp_path / "nope.mcap", "no such file")]
    res = run_clis([["experiments/replay.py", str(p), *a] for p, _ in cases
                    for a in ([], ["--verify"])], timeout=60)
    for (p, needle), r in zip([c for c in cases for _ in (0, 1)], res, strict=True):
        assert r.returncode == 1
        _one_error(r, f"{p}: {needle}" if needle != "no such file" else needle)


# -- compare ---------------------------------------------------------------------------------
def _copy_run(runs, root, name):
    d = root / name
    shutil.copytree(runs["zstd"], d)
    return d


def _edit_summary(d, **fields):
    s = json.loads((d / "summary.json").read_text())
    s.update(fields)
    (d / "summary.json").write_text(json.dumps(s))


def test_compare_marks_every_damaged_run_broken(runs, tmp_path):
    from analysis import compare

    root = tmp_path / "runs"
    good = _copy_run(runs, root, "good")
    data = (good / "run.mcap").read_bytes()
    for name, extra in (("appended", b"junk"), ("doubled", data)):
        (_copy_run(runs, root, name) / "run.mcap").write_bytes(data + extra)
    _edit_summary(_copy_run(runs, root, "config_list"), config=[1, 2])
    _edit_summary(_copy_run(runs, root, "moves_huge"), moves=1e30)
    _edit_summary(_copy_run(runs, root, "moves_text"), moves="3")
    _edit_summary(_copy_run(runs, root, "contradicts"), moves=5)
    _edit_summary(_copy_run(runs, root, "other_hash"), config_hash="0" * 64)
    meta = _copy_run(runs, root, "bad_meta")
    s, e = metadata_spans(data)["icarus.result"]
    b = bytearray(data)
    at = data.index(b"true", s, e) if b"true" in data[s:e] else data.index(b"false", s, e)
    b[at] = ord("x")
    (meta / "run.mcap").write_bytes(bytes(b))
    seed = _copy_run(runs, root, "bad_seed")  # icarus.run seed "0" -> "7": no CRC covers it
    s, e = metadata_spans(data)["icarus.run"]
    i = data.index(b"seed", s, e) + 4 + 4  # the key, then the value's length prefix
    b = bytearray(data)
    b[i] = ord("7")
    (seed / "run.mcap").write_bytes(bytes(b))
    df = compare.load(root).set_index("run")
    assert df.loc["good", "status"] == "ok"
    for name in ("appended", "doubled", "config_list", "moves_huge", "moves_text",
                 "contradicts", "other_hash", "bad_meta", "bad_seed"):
        assert df.loc[name, "status"] == "broken", (name, df.loc[name, "problem"])
    assert "trailing data" in df.loc["appended", "problem"]
    assert "contradicts" in df.loc["contradicts", "problem"]
    assert "field moves" in df.loc["moves_huge", "problem"]
    r = run_cli("analysis/compare.py", str(root), "--out", str(tmp_path / "out"))
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert "icarus.run says seed '7'" in df.loc["bad_seed", "problem"]
    assert r.stderr.count("broken run:") == 9


def test_compare_salvages_a_killed_run_from_its_mcap(runs, tmp_path):
    """A killed run leaves the placeholder summary (0 cycles, 0 moves, complete false) and a
    cut MCAP: its row has the cycles and moves the readable cycle records hold."""
    from analysis import compare

    d = _copy_run(runs, tmp_path, "killed")
    _edit_summary(d, complete=False, cycles=0, moves=0, success=False,
                  failure_reason="run did not finish (killed, or still running)")
    data = (d / "run.mcap").read_bytes()
    (d / "run.mcap").write_bytes(data[: len(data) // 2])  # before icarus.result
    part = mcapio.read(d / "run.mcap")
    cycles = [m.json() for m in part.topic("/icarus/cycle")]
    row = compare.load(tmp_path).set_index("run").loc["killed"]
    assert row["status"] == "broken" and row["source"] == "mcap-cycles"
    assert row["cycles"] == len(cycles) > 0 and row["moves"] == cycles[-1]["moves"] > 0


def test_compare_finds_damage_no_crc_covers(runs, tmp_path):
    """Bytes of the header and of a metadata value (no CRC covers them) changed after the run:
    the sha256 the run recorded in summary.json calls the run broken."""
    from analysis import compare

    root = tmp_path / "runs"
    data = (runs["zstd"] / "run.mcap").read_bytes()
    s, e = metadata_spans(data)["icarus.run"]
    for name, at in (("header", 30), ("run_meta", (s + e) // 2), ("last_meta", e - 2)):
        b = bytearray(data)
        b[at] = (b[at] + 1) % 256
        (_copy_run(runs, root, name) / "run.mcap").write_bytes(bytes(b))
    _copy_run(runs, root, "good")
    df = compare.load(root).set_index("run")
    assert df.loc["good", "status"] == "ok", df.loc["good", "problem"]
    for name in ("header", "run_meta", "last_meta"):
        assert df.loc[name, "status"] == "broken", (name, df.loc[name, "problem"])
    assert "changed since the run wrote it" in df.loc["header", "problem"]
