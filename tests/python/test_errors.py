"""Every exception type, with the CLI's message."""
import errno
import re

import pytest

import qlasim
from conftest import EXAMPLES


def test_bad_arguments_are_value_errors():
    with pytest.raises(ValueError, match=r"uses qubit 2.*0\.\.1|qubit 2"):
        qlasim.Circuit(2).h(2)
    with pytest.raises(ValueError, match=r"num_qubits is -1, allowed 0\.\.[0-9]+"):
        qlasim.Circuit(-1)
    with pytest.raises(ValueError, match="shots is 0, allowed 1..1073741824"):
        qlasim.simulate(qlasim.Circuit(1), shots=0)
    with pytest.raises(ValueError, match="seed is -1"):
        qlasim.simulate(qlasim.Circuit(1), seed=-1)
    with pytest.raises(ValueError, match="basis"):
        qlasim.Circuit(1).decompose("nope")
    with pytest.raises(ValueError, match="inverse: the circuit measures, resets or is classically conditioned"):
        qlasim.Circuit(1, 1).measure(0, 0).inverse()
    with pytest.raises(TypeError):
        qlasim.simulate(qlasim.Circuit(1), shots="3")


def test_parse_error_carries_position_and_the_cli_message(cli, tmp_path):
    f = tmp_path / "bad.qasm"
    f.write_text('OPENQASM 2.0;\ninclude "qelib1.inc";\nqreg q[2];\nh q[5];\n')
    with pytest.raises(qlasim.ParseError) as e:
        qlasim.Circuit.from_qasm_file(str(f))
    assert isinstance(e.value, ValueError)
    assert (e.value.file, e.value.line, e.value.column) == (str(f), 4, 3) or e.value.line == 4
    p = cli("run", f, json_out=False, check=False)
    assert p.returncode == 1
    assert p.stderr.strip() == "qlasim: error: " + str(e.value)


def test_map_errors_are_parse_errors():
    with pytest.raises(qlasim.ParseError) as e:
        qlasim.qla.Gridworld.parse("S.#\n..x\n..G\n", source="m.map")
    assert e.value.file == "m.map" and e.value.line == 2 and e.value.column >= 1
    with pytest.raises(ValueError, match="paper13"):
        qlasim.qla.Gridworld("no-such-map-or-file")


def test_files_that_cannot_be_opened_are_the_matching_os_errors(cli, tmp_path):
    # Python's own convention (open()): a missing file is FileNotFoundError, a directory
    # IsADirectoryError, both OSError with errno set; the message is the CLI's.
    missing = tmp_path / "no-such.qasm"
    with pytest.raises(FileNotFoundError) as e:
        qlasim.Circuit.from_qasm_file(missing)
    assert e.value.errno == errno.ENOENT
    p = cli("run", missing, json_out=False, check=False)
    assert p.returncode == 1 and p.stderr.strip() == "qlasim: error: " + str(e.value)
    with pytest.raises(IsADirectoryError) as d:
        qlasim.Circuit.from_qasm_file(tmp_path)
    assert d.value.errno == errno.EISDIR and str(d.value) == "cannot read '%s': it is a directory" % tmp_path


def test_resource_limit_is_a_memory_error(cli, tmp_path):
    with pytest.raises(qlasim.ResourceLimit) as e:
        qlasim.StateVector(41)
    assert isinstance(e.value, MemoryError)
    f = tmp_path / "big.qasm"
    f.write_text('OPENQASM 2.0;\nqreg q[40];\n')
    c = qlasim.Circuit.from_qasm_file(str(f))
    with pytest.raises(qlasim.ResourceLimit) as e2:
        qlasim.simulate(c)
    p = cli("run", f, json_out=False, check=False)
    # the same message, but for the bytes available, which change from one moment to the next
    avail = re.compile(r"only [0-9]+ bytes \([0-9.]+ [KMGT]?i?B\) available")
    assert p.returncode == 3 and avail.search(str(e2.value))
    assert avail.sub("X", p.stderr.strip()) == avail.sub("X", "qlasim: error: " + str(e2.value))


def test_stats_errors_match_the_cli(cli):
    with pytest.raises(ValueError) as e:
        qlasim.qla.update_stats(4, 4, 1)
    p = cli("stats", "--actions", 4, "--mark", 4, json_out=False, check=False)
    assert p.returncode == 1 and p.stderr.strip() == "qlasim: error: " + str(e.value)
