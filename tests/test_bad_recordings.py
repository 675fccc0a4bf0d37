"""Truncated, corrupted and non-MCAP recordings given to ``replay.py``: a clear error line
(which file, where it ends: byte and cycle), what is readable salvaged, no traceback."""

from __future__ import annotations

import random

import pytest

from experiments import mcapio
from tests.exp_helpers import execute, run_clis

KIN = ["sim=kinematic", "recording.rrd=false", "recording.chunk_size=2048"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A kinematic partial_L run recorded with small zstd chunks, and one uncompressed."""
    base = tmp_path_factory.mktemp("bad_rec")
    out = {}
    for label, extra in (("zstd", []), ("none", ["recording.compression=none"])):
        execute(base / label, [*KIN, *extra])
        out[label] = base / label / "run.mcap"
    return out


def _cut(src, dst, frac):
    data = src.read_bytes()
    dst.write_bytes(data[: int(len(data) * frac)])
    return dst


def _is_prefix(part, full):
    assert 0 < len(part.messages) < len(full.messages)
    assert [(m.topic, m.log_time, m.data) for m in part.messages] == [
        (m.topic, m.log_time, m.data) for m in full.messages[: len(part.messages)]]


def test_truncated_keeps_the_cycles_before_the_cut(runs, tmp_path):
    """Cut at 45 % (inside the data section): the cycles before the cut are read, the cut is
    located by byte."""
    full = mcapio.read(runs["zstd"])
    assert not full.truncated and full.last_cycle() == 7
    cut = _cut(runs["zstd"], tmp_path / "cut.mcap", 0.45)
    part = mcapio.read(cut)
    assert part.truncated and part.cut_offset == cut.stat().st_size
    n = cut.stat().st_size
    assert part.error.startswith(f"truncated at byte {n} (file is {n} bytes; the footer is "
                                 "missing): cut inside a record starting at byte")
    _is_prefix(part, full)
    assert 1 <= part.last_cycle() < 7
    assert part.cut_note().endswith(f"after cycle {part.last_cycle()}")


def test_truncated_inside_an_uncompressed_chunk_salvages_its_records(runs, tmp_path):
    """An uncompressed chunk cut short: its complete records are kept too."""
    full = mcapio.read(runs["none"])
    data = runs["none"].read_bytes()
    # cut in the middle of the last chunk record that holds a cycle message
    spans, p = [], len(mcapio.MAGIC)
    while p + 9 <= len(data):
        end = p + 9 + int.from_bytes(data[p + 1:p + 9], "little")
        if data[p] == 0x06 and b'"cycle"' in data[p:end]:
            spans.append((p, end))
        p = end
    start, end = spans[-1]
    cut = tmp_path / "mid_chunk.mcap"
    cut.write_bytes(data[: (start + end) // 2])
    part = mcapio.read(cut)
    assert "records of the cut chunk salvaged" in part.error, part.error
    _is_prefix(part, full)
    whole = mcapio.read(_cut(runs["none"], tmp_path / "at_chunk.mcap", start / len(data)))
    assert len(part.messages) > len(whole.messages)


def test_corrupted_bytes_stop_at_the_damaged_record(runs, tmp_path):
    """Random bytes written over the middle: the damaged record is named by its bytes and
    everything before it is kept (chunk CRCs are checked)."""
    full = mcapio.read(runs["none"])
    data = bytearray(runs["none"].read_bytes())
    rng = random.Random(7)
    mid = len(data) // 2
    data[mid:mid + 64] = bytes(rng.randrange(256) for _ in range(64))
    bad = tmp_path / "corrupt.mcap"
    bad.write_bytes(bytes(data))
    part = mcapio.read(bad)
    assert part.truncated and part.error.startswith(("corrupted record", "truncated")), part.error
    assert part.cut_offset is not None and part.cut_offset <= mid
    _is_prefix(part, full)


@pytest.mark.parametrize("content,needle", [
    (b"", "empty file (0 bytes), not an MCAP recording"),
    (b"hello, not a recording\n", "not an MCAP file (starts with b'hello, n'"),
    (b"\x89MC", "not an MCAP file"),
    (bytes(random.Random(3).randrange(256) for _ in range(4096)), "not an MCAP file"),
])
def test_not_an_mcap_file_is_a_recording_error(tmp_path, content, needle):
    f = tmp_path / "x.mcap"
    f.write_bytes(content)
    with pytest.raises(mcapio.RecordingError, match="x.mcap: ") as e:
        mcapio.read(f)
    assert needle in str(e.value)


def test_replay_command_line_on_bad_recordings(runs, tmp_path):
    """replay.py (plain, --verify, --cycle) on a cut file, --verify on a corrupted one, and
    on empty / text / random files: exit 1 and one error line naming the file, no
    traceback; the readable part is shown and verified."""
    cut = _cut(runs["zstd"], tmp_path / "cut.mcap", 0.45)
    k = mcapio.read(cut).last_cycle()
    corrupt = bytearray(runs["zstd"].read_bytes())
    corrupt[len(corrupt) // 2:len(corrupt) // 2 + 32] = b"\xff" * 32
    (tmp_path / "corrupt.mcap").write_bytes(bytes(corrupt))
    (tmp_path / "empty.mcap").write_bytes(b"")
    (tmp_path / "text.mcap").write_text("just text\n")
    (tmp_path / "noise.mcap").write_bytes(bytes(random.Random(5).randrange(256) for _ in range(999)))
    jobs = [
        ("cut.mcap", [], f"after cycle {k}"),
        ("cut.mcap", ["--verify"], "readable messages match the re-execution"),
        ("corrupt.mcap", ["--verify"], "corrupted record"),
        ("empty.mcap", [], "empty file (0 bytes)"),
        ("empty.mcap", ["--verify"], "empty file (0 bytes)"),
        ("text.mcap", ["--cycle", "1"], "not an MCAP file"),
        ("noise.mcap", [], "not an MCAP file"),
    ]
    results = run_clis([["experiments/replay.py", str(tmp_path / f), *a] for f, a, _ in jobs])
    for (f, a, needle), r in zip(jobs, results, strict=True):
        label = (f, a, r.stdout[-500:], r.stderr)
        assert r.returncode == 1, label
        assert "Traceback" not in r.stdout + r.stderr, label
        err = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
        assert len(err) == 1 and err[0].startswith(f"error: {tmp_path / f}: "), label
        assert needle in err[0], label
    plain = results[0].stdout
    assert f"cycles: 1..{k}" in plain and "incomplete: truncated at byte" in plain
    (r,) = run_clis([["experiments/replay.py", str(cut), "--cycle", "1"]])
    assert r.returncode == 0 and r.stdout.startswith("cycle 1 ") and "warning:" in r.stderr
