"""The spec of a recorded run, rebuilt from the recording alone (config and knowledge texts
as recorded), for re-executing it (``replay.py --verify``) or posing its world."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

from icarus.errors import IcarusError

from . import mcapio
from .mcapfields import metadata_spans
from .spec import KnowledgeFile, RunSpec, canonical_json, config_hash, make_spec, resolve_knowledge


def recorded_spec(rec: mcapio.Recording, data: bytes | None = None) -> RunSpec:
    """The run's spec from the recording: config and knowledge texts as recorded. A config
    hash that does not match the recorded config raises, saying which record disagrees
    (``data``: the file's bytes, to locate them)."""
    rec.check_version()
    config = rec.config()
    meta = rec.metadata.get("icarus.knowledge", {})
    try:
        names = json.loads(meta.get("files", "[]"))
        data_ = dict(config, run_id=rec.metadata.get("icarus.run", {}).get("run_id"))
        files = [_knowledge(str(n), meta.get(f"file:{n}", "")) for n in names]
        spec = make_spec(data_, knowledge=tuple(files))
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise mcapio.RecordingError(f"the recorded config or knowledge cannot be used "
                                    f"(damaged metadata?): {type(exc).__name__}: {exc}") from None
    recorded = rec.metadata.get("icarus.run", {}).get("config_hash")
    if recorded and recorded != spec.config_hash:
        if rec.truncated:
            raise mcapio.RecordingError("the readable metadata does not reproduce the recorded "
                                        "config hash (it is damaged or cut)")
        raise mcapio.RecordingError(_hash_mismatch(rec, spec, recorded, data))
    return spec


def _knowledge(name: str, text: str) -> KnowledgeFile:
    digest = hashlib.sha256(text.encode()).hexdigest()
    try:
        path = resolve_knowledge([name])[0].path
    except IcarusError:
        path = ""
    return KnowledgeFile(name, path, digest, text)


def _hash_mismatch(rec: mcapio.Recording, spec: RunSpec, recorded: str, data: bytes | None) -> str:
    """Why the recorded config hash differs from the recomputed one, as far as the file
    itself can tell (MCAP stores no CRC for metadata records)."""
    head = (f"config hash of the recording ({recorded[:12]}) differs from the one recomputed "
            f"from its icarus.config and icarus.knowledge ({spec.config_hash[:12]})")
    run = rec.metadata.get("icarus.run", {})
    spans = metadata_spans(data) if data is not None else {}

    def at(name: str) -> str:
        s = spans.get(name)
        return f"the {name} metadata record (bytes {s[0]}..{s[1]})" if s else f"{name}"

    if not re.fullmatch(r"[0-9a-f]{64}", recorded):
        return f"{head}: {at('icarus.run')} is damaged (config_hash is not a sha256 digest)"
    if rec.metadata["icarus.config"]["json"] != canonical_json(spec.config):
        return (f"{head}: {at('icarus.config')} is damaged (not the canonical JSON the "
                "recorder writes)")
    c = spec.config
    for key, value in (("seed", str(c["seed"])), ("sim", str(c["sim"]["kind"])),
                       ("goal", str(c["goal"])), ("layout", spec.layout_label),
                       ("solver", spec.solver_label)):
        if key in run and run[key] != value:
            return (f"{head}: the metadata contradicts itself, so it is damaged: "
                    f"{at('icarus.run')} says {key} {run[key]!r}, {at('icarus.config')} "
                    f"says {value!r}")
    disk = _disk_knowledge(spec)
    if disk is not None and config_hash(spec.config, disk[0]) == recorded:
        return (f"{head}: {at('icarus.knowledge')} is damaged: its text of {disk[1]} differs "
                "from that file on disk, which reproduces the recorded hash")
    rid = str(run.get("run_id", ""))
    if rid.endswith("-" + spec.config_hash[:8]):
        return f"{head}: {at('icarus.run')} is damaged (its run_id carries the recomputed hash)"
    return (f"{head}: {at('icarus.config')}, {at('icarus.knowledge')} or {at('icarus.run')} "
            "was altered after the recording was made, or the recording comes from code that "
            "hashes configs differently")


def _disk_knowledge(spec: RunSpec) -> tuple[tuple[KnowledgeFile, ...], str] | None:
    """The spec's knowledge with the texts of the files on disk, and the first file whose
    recorded text differs (``None`` if none differs or a file cannot be read)."""
    files, changed = [], None
    for k in spec.knowledge:
        try:
            text = Path(k.path).read_text(encoding="utf-8") if k.path else None
        except (OSError, UnicodeDecodeError):
            text = None
        if text is None:
            return None
        if text != k.text and changed is None:
            changed = k.name
        files.append(KnowledgeFile(k.name, k.path, hashlib.sha256(text.encode()).hexdigest(),
                                   text))
    return (tuple(files), changed) if changed else None
