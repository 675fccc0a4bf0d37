"""The benchmarks' command line (the sections live in experiments/bench/, registered in
experiments/bench/registry.py): ``python experiments/benchmark.py --help``."""

from __future__ import annotations

import sys

from experiments.bench.common import predict as _predict  # noqa: F401 - tests, old name
from experiments.bench.common import slope  # noqa: F401 - the tests use it from here
from experiments.bench.registry import SECTIONS  # noqa: F401
from experiments.bench.runner import main

if __name__ == "__main__":
    sys.exit(main())
