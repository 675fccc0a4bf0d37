# No fault injected (the default). Other choices: push, slip, noise (icarus/faults.py).
kind: none
