# No fault injected (the default). Other choices: push, slip, noise (domains/blocks/faults.py).
kind: none
