# icarus-mahru: one run = layout x solver x sim x knowledge, recorded under recordings/<run-id>/.
# Or a run of another domain (domain=subtraction|delivery|stacking, conf/domain/): its own
# world and knowledge; layout, sim, faults and knowledge do not apply to it.
# Schema (types, allowed keys): experiments/schema.py (structured configs in Hydra's ConfigStore).
defaults:
  - icarus_schema
  - layout: partial_L
  - solver: extended
  - sim: mujoco
  - knowledge: default
  - recording: default
  - faults: none
  - domain: blocks  # another domain's file sets its goal (so config.yaml states none)
  - override hydra/job_logging: stdout
  - override hydra/hydra_logging: default
  - _self_

seed: 0
# goal: a goal in the knowledge syntax; variables (?b1 ...) make it underspecified. Its
# default, "(letter-t ?b1 ?b2 ?b3 ?b4 ?b5 ?b6 ?b7)", is the schema's (experiments/schema.py);
# another domain's conf/domain/<name>.yaml sets its own (a conjunction may be given:
# goal='((on a b) (on b c))').
max_cycles: 600  # MuJoCo needs 25-32 cycles per move (0.5 s cycles); the 11-block letters about 240
# Agent settings.
tolerance: 0.005  # [m] position tolerance of the percept tests (blocks; a domain run: the domain's own)
learning: true
# Where recordings go; run_id null = derived from the config (<layout>-<solver>-<sim>-s<seed>-<hash>).
output_root: recordings
run_id: null
# A run whose recording is complete (and intact) for the same config is skipped; a folder
# holding another config's run is refused; force=true runs again, replacing the old run's files.
force: false
# What a single run prints: quiet=true no live lines on stderr (one per move and event), only
# the summary at the end; json=true that summary as JSON on stdout (for scripts). Neither
# changes the run or its recording (kept out of the config hash, like output_root).
quiet: false
json: false
# viewer=spawn streams a single run live to a Rerun viewer it starts; viewer=serve-web to a web
# viewer (headless host; the address is printed). Not part of the run either.
viewer: none
# Multirun jobs go to ${output_root}/sweeps/<sweep name>/<override_dirname>[+hash]/; an empty
# sweep_name = sweep-<hash of the sweep's arguments> (experiments/sweepdirs.py).
sweep_name: ""

hydra:
  run:
    dir: .   # no chdir, nothing written here: the pipeline writes ${output_root}/<run-id>/
  sweep:
    dir: ${output_root}/sweeps/${icarus_sweep_name:${sweep_name},${hydra.overrides.task}}
    subdir: ${icarus_job_subdir:${hydra:job.override_dirname}}
  callbacks:
    sweep_summary:
      _target_: experiments.callbacks.SweepSummary
  output_subdir: null   # no .hydra/ folders; the resolved config is in run.mcap and summary.json
  hydra_logging:
    root:
      level: WARNING   # no "Launching"/"#k : overrides" lines: the sweep callback prints one per job
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [sweep_name, output_root, run_id, force, quiet, json, viewer,
                       knowledge.files]
