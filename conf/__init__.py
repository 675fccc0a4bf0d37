"""The shipped Hydra configs (``config.yaml`` and its groups) and knowledge files: data only.

A package so that a wheel installs them beside the code (``pyproject.toml``: package-data);
``experiments.spec.CONF_DIR`` finds them there as in a checkout, and Hydra reads them as files.
"""
