#!/usr/bin/env python3
"""Circuits from Python: build, simulate, sample, read and write OpenQASM, decompose.

Run from a build tree:  PYTHONPATH=build/python /usr/bin/python3 examples/python/circuit.py
"""
import math

import numpy as np

import qlasim

# A 3-qubit GHZ state, gate by gate (the names are OpenQASM's).
ghz = qlasim.Circuit(3).h(0).cx(0, 1).cx(1, 2)
result = qlasim.simulate(ghz)
print("GHZ probabilities by basis index (qubit 0 = least significant bit):")
for index, p in enumerate(result.probabilities):
    if p > 1e-12:
        print(f"  |{index:03b}>  {p:.3f}")

# The amplitudes are a NumPy view of the simulator's memory (no copy).
amps = result.state.amplitudes()
assert np.isclose(amps[0b111], 1 / math.sqrt(2))

# Measure into classical bits and sample; the same seed gives the counts of `qlasim run --seed 42`.
measured_c = qlasim.Circuit(3, 3).compose(ghz)
for q in range(3):
    measured_c.measure(q, q)
counts = qlasim.simulate(measured_c, shots=1000, seed=42).counts
print("counts (c[2]..c[0]):", counts)
assert set(counts) == {"000", "111"}

# OpenQASM in and out.
text = measured_c.to_qasm3()
again = qlasim.Circuit.from_qasm(text)
assert again == measured_c
print("OpenQASM 3 has", len(text.splitlines()), "lines")

# A multi-controlled Z in three bases: counts and depth.
c = qlasim.Circuit(3).h(0).h(1).h(2).mcz([0, 1, 2])
for basis in ("native", "cx-u", "clifford-t"):
    d = c.decompose(basis)
    print(f"{basis:11s} depth {d.depth():3d}  gates {dict(sorted(d.counts().items()))}")

# Errors are Python exceptions with the command line's messages.
try:
    qlasim.Circuit.from_qasm("OPENQASM 2.0;\nqreg q[1];\nfoo q[0];\n", "bad.qasm")
except qlasim.ParseError as e:
    print(f"ParseError at {e.file}:{e.line}:{e.column}")
