"""simulate() and StateVector against `qlasim run --json` for the same inputs and seeds."""
import math

import numpy as np
import pytest

import qlasim
from conftest import EXAMPLES


def qft(n):
    c = qlasim.Circuit(n)
    c.x(0).x(2)  # a non-trivial input basis state
    for j in reversed(range(n)):
        c.h(j)
        for k in reversed(range(j)):
            c.cp(math.pi / 2 ** (j - k), k, j)
    for j in range(n // 2):
        c.swap(j, n - 1 - j)
    return c


@pytest.mark.parametrize("name", ["bell.qasm", "grover3.qasm"])
def test_probabilities_and_counts_equal_the_cli(cli, name):
    path = EXAMPLES / name
    c = qlasim.Circuit.from_qasm_file(str(path))
    want = cli("run", path, "--json", "--statevector")
    got = qlasim.simulate(c)
    assert got.num_qubits == want["num_qubits"] and got.num_clbits == want["num_clbits"]
    assert np.array_equal(got.probabilities, np.array(want["probabilities"]))
    amps = np.array([complex(re, im) for re, im in want["amplitudes"]])
    assert np.array_equal(got.state.amplitudes(), amps)
    want = cli("run", path, "--json", "--shots", 1000, "--seed", 7)
    got = qlasim.simulate(c, shots=1000, seed=7)
    assert got.shots == want["shots"] == 1000
    assert got.counts == want["counts"]


def test_qft_equals_the_cli(cli, tmp_path):
    c = qft(5)
    f = tmp_path / "qft.qasm"
    f.write_text(c.to_qasm3())
    want = cli("run", f, "--json", "--shots", 500, "--seed", 3)
    got = qlasim.simulate(c, shots=500, seed=3)
    assert np.allclose(got.probabilities, want["probabilities"], atol=1e-15)
    assert got.counts == want["counts"]
    # the QFT of a basis state is uniform in magnitude
    assert np.allclose(got.probabilities, 1 / 32, atol=1e-12)


def test_dynamic_circuit_equals_the_cli(cli):
    path = EXAMPLES / "teleport.qasm"
    c = qlasim.Circuit.from_qasm_file(str(path))
    want = cli("run", path, "--json", "--shots", 300, "--seed", 11)
    got = qlasim.simulate(c, shots=300, seed=11)
    assert got.dynamic and got.state is None and got.probabilities is None
    assert got.counts == want["counts"]
    assert qlasim.simulate(c, seed=1).shots == 1024  # the CLI's default for dynamic circuits


def test_bit_order_qubit0_is_least_significant():
    r = qlasim.simulate(qlasim.Circuit(3).x(0))
    assert r.probabilities[1] == 1.0
    r = qlasim.simulate(qlasim.Circuit(3, 3).x(0).measure(0, 2), shots=5, seed=1)
    assert r.counts == {"100": 5}  # c[2]..c[0]
    r = qlasim.simulate(qlasim.Circuit(3).x(1), shots=4, seed=1)
    assert r.counts == {"010": 4}  # no measurement: keyed by q[2]..q[0]


def test_view_aliases_the_state_and_copy_does_not():
    sv = qlasim.StateVector(3)
    view = sv.amplitudes()
    copy = sv.amplitudes(copy=True)
    assert view.dtype == np.complex128 and view.shape == (8,)
    sv.apply(qlasim.Circuit(3).x(2))
    assert view[4] == 1 and view[0] == 0  # the view sees the simulator's writes
    assert copy[0] == 1 and copy[4] == 0
    view[:] = 0
    view[7] = 1j  # and the simulator sees the view's
    assert sv.probabilities()[7] == 1.0
    assert np.shares_memory(view, sv.amplitudes())
    r = qlasim.simulate(qlasim.Circuit(1).h(0))
    v = r.state.amplitudes()
    del r
    assert np.allclose(np.abs(v) ** 2, 0.5)  # the view keeps its state alive


def test_sample_is_reproducible():
    sv = qlasim.StateVector(2)
    sv.apply(qlasim.Circuit(2).h(0).h(1))
    a, b = sv.sample(1000, seed=5), sv.sample(1000, seed=5)
    assert a.dtype == np.uint64 and np.array_equal(a, b)
    assert set(np.unique(a)) == {0, 1, 2, 3}
