"""The simulated robot: a byte-level SSC-32 emulator, its clocks, and two ways to reach it."""
