"""Path arguments as the file system has them: str, bytes or os.PathLike, and names that are not
UTF-8 (b'\\xff.qasm' is a legal Linux file name; os.fsdecode makes it a str with a surrogate escape)."""
import os
import pathlib

import pytest

import qlasim
from qlasim import qla

BELL = b'OPENQASM 2.0;\ninclude "qelib1.inc";\nqreg q[2];\nh q[0];\ncx q[0],q[1];\n'


def odd_name(tmp_path, name):
    """tmp_path / name as the file system's bytes (name: bytes that are not UTF-8)."""
    return os.fsencode(tmp_path) + b"/" + name


def test_a_file_name_that_is_not_utf8_reads_as_bytes_str_and_path(tmp_path):
    raw = odd_name(tmp_path, b"\xff.qasm")
    with open(raw, "wb") as f:
        f.write(BELL)
    bell = qlasim.Circuit(2).h(0).cx(0, 1)
    for path in (raw, os.fsdecode(raw), pathlib.Path(os.fsdecode(raw))):
        assert qlasim.Circuit.from_qasm_file(path) == bell, repr(path)
    # from_qasm's filename is a path too: includes resolve relative to its folder.
    folder = odd_name(tmp_path, b"\xfe")
    os.mkdir(folder)
    with open(folder + b"/g.inc", "wb") as f:
        f.write(b"gate g a, b { h a; cx a, b; }\n")
    text = 'OPENQASM 2.0;\ninclude "qelib1.inc";\ninclude "g.inc";\nqreg q[2];\ng q[0], q[1];\n'
    assert qlasim.Circuit.from_qasm(text, folder + b"/main.qasm") == bell
    assert qlasim.Circuit.from_qasm(text, pathlib.Path(os.fsdecode(folder)) / "main.qasm") == bell


def test_errors_name_such_a_file_as_os_fsdecode_does(tmp_path):
    raw = odd_name(tmp_path, b"\xfe.qasm")
    with open(raw, "wb") as f:
        f.write(b"OPENQASM 2.0;\nqreg q[1];\nfoo q[0];\n")
    with pytest.raises(qlasim.ParseError) as e:
        qlasim.Circuit.from_qasm_file(raw)
    assert os.fsencode(e.value.file) == raw and (e.value.line, e.value.column) == (3, 1)
    assert str(e.value).startswith(os.fsdecode(raw) + ":3:1: undefined gate 'foo'")
    with pytest.raises(FileNotFoundError, match="cannot open '" + os.fsdecode(raw + b"x")):
        qlasim.Circuit.from_qasm_file(raw + b"x")
    with pytest.raises(ValueError, match="path contains a null byte"):
        qlasim.Circuit.from_qasm_file(raw + b"\0.txt")
    with pytest.raises(TypeError, match="path must be a str, bytes or an os.PathLike, got int"):
        qlasim.Circuit.from_qasm_file(3)


def test_map_files_with_such_names(tmp_path):
    raw = odd_name(tmp_path, b"\xff.map")
    with open(raw, "w") as f:
        f.write(qla.Gridworld("open13").to_text())
    for path in (raw, os.fsdecode(raw), pathlib.Path(os.fsdecode(raw))):
        world = qla.Gridworld(path)
        assert os.fsencode(world.name) == raw and world.to_text() == qla.Gridworld("open13").to_text()
    records, summary = qla.learn(raw, "td", episodes=2, seeds=1, max_steps=50, threads=1)
    assert len(records) == 2
    assert summary["map"] == os.fsdecode(raw).replace("\udcff", "\ufffd")  # JSON text is UTF-8
