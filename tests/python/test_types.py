"""Argument conversion: integral types, paths and the documented exception types (docs/python.md)."""
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import qlasim
from qlasim import qla
from conftest import EXAMPLES


def test_numpy_integers_are_accepted_everywhere():
    i = np.int64
    c = qlasim.Circuit(i(2), np.int32(1)).h(i(0)).cx(np.uint8(0), i(1)).measure(i(1), i(0))
    assert c.num_qubits == 2 and len(c) == 3
    r = qlasim.simulate(c, shots=i(5), seed=np.uint64(3))
    assert r.shots == 5 and r.counts == qlasim.simulate(c, shots=5, seed=3).counts
    sv = qlasim.StateVector(i(2))
    sv.set_basis_state(i(3))
    assert list(sv.sample(i(4), seed=i(1))) == [3, 3, 3, 3]
    assert c[i(0)].name == "h"
    reg = qla.compile_register(i(4), i(3), i(1))
    assert reg == qla.compile_register(4, 3, 1)
    a, _ = qla.learn("open13", "td", episodes=i(3), seeds=i(1), seed=i(1), max_steps=i(50), threads=i(1))
    b, _ = qla.learn("open13", "td", episodes=3, seeds=1, seed=1, max_steps=50, threads=1)
    assert (a == b).all()


def test_bools_floats_and_strings_are_type_errors():
    for bad in (True, np.bool_(True), 1.0, "1", None):
        with pytest.raises(TypeError):
            qlasim.Circuit(2).h(bad)
    with pytest.raises(TypeError, match="shots must be an int"):
        qlasim.simulate(qlasim.Circuit(1), shots=2.0)
    with pytest.raises(TypeError, match="phase must be a number"):
        qla.compile_register(4, 3, 1, phase=[1])
    with pytest.raises(TypeError):
        qla.compile_register(4, 3, 1, varphi={})
    assert qla.compile_register(4, 3, 1, phase=np.float64(0.5), varphi=1) == qla.compile_register(4, 3, 1, phase=0.5,
                                                                                                   varphi=1.0)


def test_out_of_range_integers_name_the_argument_and_range():
    with pytest.raises(ValueError, match=r"'h' qubit: qubit 1099511627776 is out of range, allowed 0\.\.1"):
        qlasim.Circuit(2).h(2**40)
    with pytest.raises(ValueError, match=r"qubit -1099511627776 is out of range, allowed 0\.\.1"):
        qlasim.Circuit(2).cx(0, -2**40)
    with pytest.raises(ValueError, match=r"classical bit 1099511627776 is out of range, allowed 0\.\.0"):
        qlasim.Circuit(1, 1).measure(0, 2**40)
    with pytest.raises(ValueError, match=r"allowed 0\.\.2"):
        qlasim.Circuit(3).mcx([0, 2**40], 2)
    with pytest.raises(ValueError, match=r"learn: episodes is 1000000000000, allowed 1\.\.10000000"):
        qla.learn("paper13", "td", episodes=10**12, seeds=1)
    with pytest.raises(ValueError, match=r"learn: seeds is 1000000000000, allowed 1\.\.100000"):
        qla.learn("paper13", "td", episodes=1, seeds=10**12)
    with pytest.raises(ValueError, match=r"learn: max-steps is 0, allowed 1\.\.100000000"):
        qla.learn("paper13", "td", episodes=1, seeds=1, max_steps=0)
    with pytest.raises(ValueError, match=r"actions is 1180591620717411303424, allowed 2\.\.65536"):
        qla.compile_register(2**70, 0, 1)
    with pytest.raises(ValueError, match=r"mark is 1180591620717411303424, allowed 0\.\.3 for 4 actions"):
        qla.compile_register(4, 2**70, 1)
    with pytest.raises(ValueError, match=r"StateVector: num_qubits is -1, allowed 0\.\.40"):
        qlasim.StateVector(-1)
    with pytest.raises(ValueError, match=r"StateVector: num_qubits is -1099511627776, allowed 0\.\.40"):
        qlasim.StateVector(-2**40)
    with pytest.raises(qlasim.ResourceLimit, match=r"StateVector: num_qubits is 1099511627776, allowed 0\.\.40"):
        qlasim.StateVector(2**40)
    with pytest.raises(IndexError):
        qlasim.Circuit(1).h(0)[2**70]


def test_too_many_shots_is_a_resource_limit():
    for shots in (2**30 + 1, 2**70):
        with pytest.raises(qlasim.ResourceLimit, match=r"shots is [0-9]+, allowed 1\.\.1073741824") as e:
            qlasim.simulate(qlasim.Circuit(1), shots=shots)
        assert isinstance(e.value, MemoryError)
        with pytest.raises(qlasim.ResourceLimit):
            qlasim.StateVector(1).sample(shots)
    for shots in (0, -1, -2**70):
        with pytest.raises(ValueError, match=r"shots is -?[0-9]+, allowed 1\.\.1073741824"):
            qlasim.simulate(qlasim.Circuit(1), shots=shots)


def test_paths_may_be_path_like():
    c = qlasim.Circuit.from_qasm_file(EXAMPLES / "bell.qasm")
    assert c == qlasim.Circuit.from_qasm_file(str(EXAMPLES / "bell.qasm"))
    assert c == qlasim.Circuit.from_qasm_file(os.fsencode(EXAMPLES / "bell.qasm"))
    with pytest.raises(TypeError, match="path must be a str, bytes or an os.PathLike"):
        qlasim.Circuit.from_qasm_file(3)


def test_messages_fit_python():
    sv = qlasim.StateVector(1)
    sv.amplitudes()[0] = np.nan
    with pytest.raises(ValueError, match="sample: the state is not finite"):
        sv.sample(3, seed=1)
    sv.amplitudes()[0] = 0
    with pytest.raises(ValueError, match="zero norm"):
        sv.sample(3, seed=1)
    with pytest.raises(ValueError, match=r"apply runs unitary circuits only: use qlasim\.simulate") as e:
        qlasim.StateVector(1).apply(qlasim.Circuit(1, 1).h(0).measure(0, 0))
    assert "generator" not in str(e.value)


# Sampling memory: 2^22 shots need 96 MiB of draws; with MemAvailable faked at 32 MiB (a private
# mount namespace, as root) they are refused before anything is allocated. The counts table is
# bounded by what it holds: 2^21 shots of 21 qubits in |+>^21 reach 2^20 distinct outcomes (112 MiB,
# and as many more would not fit) and are refused there, though their draws (48 MiB) and the state
# (32 MiB) are below the 64 MiB from which memory is checked; 2^20 shots of |0>^21, one outcome, run.
FAKE_MEMORY = r"""
import qlasim
sv = qlasim.StateVector(1)
plus = qlasim.Circuit(21)
for q in range(21):
    plus.h(q)
for call in (lambda: sv.sample(2**22, seed=1), lambda: qlasim.simulate(qlasim.Circuit(1).h(0), shots=2**22, seed=1),
             lambda: qlasim.simulate(plus, shots=2**21, seed=1), lambda: qlasim.simulate(qlasim.Circuit(21), shots=2**20, seed=1)):
    try:
        call()
    except qlasim.ResourceLimit as e:
        print("refused:", e)
    else:
        print("accepted")
print(len(sv.sample(2**20, seed=1)))  # 24 MiB: under the 64 MiB from which memory is checked
"""


def test_sampling_memory_is_checked_before_allocating(tmp_path):
    if os.geteuid() != 0 or not shutil.which("unshare") or not shutil.which("mount"):
        pytest.skip("needs root, unshare and mount to fake MemAvailable")
    fake = tmp_path / "meminfo"
    lines = pathlib.Path("/proc/meminfo").read_text().splitlines()
    fake.write_text("".join(("MemAvailable:      32768 kB" if l.startswith("MemAvailable:") else l) + "\n" for l in lines))
    script = tmp_path / "sample.py"
    script.write_text(FAKE_MEMORY)
    p = subprocess.run(["unshare", "-m", "sh", "-c", 'mount --bind "$0" /proc/meminfo && exec "$1" "$2"', str(fake),
                        sys.executable, str(script)], capture_output=True, text=True, env=dict(os.environ))
    if p.returncode != 0 and "mount" in p.stderr:
        pytest.skip("cannot bind-mount over /proc/meminfo here: " + p.stderr.strip())
    assert p.returncode == 0, p.stderr
    out = p.stdout.splitlines()
    want = ("refused: sample: 4194304 shots need 100663296 bytes (96.0 MiB) (24 bytes per shot), only 33554432 bytes "
            "(32.0 MiB) available")
    counts = ("refused: counts: 1048576 distinct outcomes so far (of 2097152 shots); as many more need 117440512 bytes "
              "(112.0 MiB) (112 bytes per outcome: a map node and a 21-character key), only 33554432 bytes (32.0 MiB) "
              "available")
    assert out == [want, want, counts, "accepted", "1048576"], p.stdout


def test_a_read_that_fails_is_an_os_error():
    # /proc/self/mem opens, but reading it fails (EIO): an OSError naming the file, not an empty circuit.
    with pytest.raises(OSError, match="/proc/self/mem"):
        qlasim.Circuit.from_qasm_file("/proc/self/mem")
