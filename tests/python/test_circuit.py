"""Circuit building, OpenQASM in and out, counts, decomposition, iteration."""
import math

import numpy as np
import pytest

import qlasim
from conftest import EXAMPLES


def test_build_chain_and_iterate():
    c = qlasim.Circuit(3, 1)
    assert c.h(0).cx(0, 1).mcz([0, 1, 2]).rz(0.25, 2).measure(2, 0) is c
    assert len(c) == 5
    names = [g.name for g in c]
    assert names == ["h", "cx", "ccz", "rz", "measure"]
    g = c[2]
    assert g.kind == "z" and g.targets == [2] and [q for q, _ in g.controls] == [0, 1]
    assert c[3].params == [0.25]
    assert c[-1].clbits == [0]
    with pytest.raises(IndexError):
        c[5]


def test_gates_are_copies():
    c = qlasim.Circuit(2).h(0)
    g = c[0]
    it = iter(c)
    c.x(1)  # growing the circuit while a gate and an iterator are held
    assert g.name == "h" and g.targets == [0]
    assert [x.name for x in it] == ["h"]  # a snapshot of the gates when iteration began
    with pytest.raises(AttributeError):
        g.targets = [1]
    listed = list(c)
    for _ in range(1000):  # reallocates the circuit's storage many times over
        c.z(0)
    del c
    assert [x.name for x in listed] == ["h", "x"] and listed[1].targets == [1]


def test_qasm_round_trip_and_counts(tmp_path):
    c = qlasim.Circuit.from_qasm_file(str(EXAMPLES / "grover3.qasm"))
    again = qlasim.Circuit.from_qasm(c.to_qasm3())
    assert again.num_qubits == c.num_qubits and len(again) == len(c)
    assert np.allclose(qlasim.simulate(again).probabilities, qlasim.simulate(c).probabilities, atol=1e-12)
    text2 = c.to_qasm2()
    assert text2.startswith("OPENQASM 2.0;")
    assert sum(c.counts().values()) == sum(1 for g in c if g.name != "barrier")
    assert c.depth() >= 1


def test_decompose_and_inverse_keep_the_unitary():
    c = qlasim.Circuit(3).h(0).ccx(0, 1, 2).cp(math.pi / 3, 2, 0).swap(0, 2)
    for basis in ("cx-u", "clifford-t"):
        if basis == "clifford-t":
            c2 = qlasim.Circuit(3).h(0).ccx(0, 1, 2).t(2)
        else:
            c2 = c
        d = c2.decompose(basis)
        assert set(d.counts()) <= ({"cx", "u"} if basis == "cx-u" else {"h", "s", "sdg", "t", "tdg", "x", "cx", "z", "y"})
        s0 = qlasim.simulate(c2).state.amplitudes()
        s1 = qlasim.simulate(d).state.amplitudes()[: 2 ** c2.num_qubits]
        # equal up to a global phase
        k = np.argmax(np.abs(s0))
        assert np.allclose(s1 * (s0[k] / s1[k]), s0, atol=1e-9)
    st = qlasim.StateVector(3)
    st.apply(c)
    st.apply(c.inverse())
    assert abs(st.amplitudes()[0]) == pytest.approx(1.0, abs=1e-12)


def test_unitary_gate_and_matrix_copy():
    m = np.array([[0, 1], [1, 0]], dtype=complex)
    c = qlasim.Circuit(1).unitary(m, [0])
    got = c[0].matrix
    got[0, 0] = 5  # a copy: the circuit is unchanged
    assert np.array_equal(c[0].matrix, m)
    assert np.allclose(qlasim.simulate(c).probabilities, [0, 1])


def test_equality():
    a, b = qlasim.Circuit(2).h(0).cx(0, 1), qlasim.Circuit(2).h(0).cx(0, 1)
    assert a == b and a[0] == b[0] and a != qlasim.Circuit(2).h(0)
    assert (a == 5) is False and (a[0] == "h") is False
