"""Inputs are size-checked before they are read; streams are read once into a buffer."""

import os
import threading

import pytest

from smcid._common.atomic import output_transaction, write_text_atomic
from smcid._common.errors import DataError, OutputPathError
from smcid._common.inputs import open_input, read_input_bytes


def _feed_fifo(path, data, *, repeat=1):
    def write():
        try:
            with open(path, "wb") as out:
                for _ in range(repeat):
                    out.write(data)
        except BrokenPipeError:  # the reader stopped at its bound
            pass

    thread = threading.Thread(target=write, daemon=True)
    thread.start()
    return thread


def test_a_regular_file_above_the_bound_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "big.csv"
    path.write_bytes(b"x" * 2048)
    with pytest.raises(DataError, match=r"big.csv: 2 KiB, more than the 1 KiB a log may hold"):
        read_input_bytes(path, max_bytes=1024, what="log")
    assert read_input_bytes(path, max_bytes=4096) == b"x" * 2048


def test_a_fifo_is_read_once_whole_and_can_be_rewound(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    data = b"".join(b"%d,%d\n" % (i, i * i) for i in range(100_000))
    thread = _feed_fifo(fifo, data)
    with open_input(fifo, max_bytes=10 * len(data)) as handle:
        first = handle.readline()
        handle.seek(0)
        assert handle.read() == data and first == b"0,0\n"
    thread.join(timeout=10)


def test_an_endless_stream_is_refused_at_the_bound(tmp_path):
    fifo = tmp_path / "zero"
    os.mkfifo(fifo)
    thread = _feed_fifo(fifo, b"\0" * 65536, repeat=64)
    with pytest.raises(DataError, match="a stream of more than 1 MiB"):
        read_input_bytes(fifo, max_bytes=1 << 20)
    thread.join(timeout=10)


@pytest.mark.parametrize(("make", "message"), [("folder", "is a folder"), ("loop", "symlink loop")])
def test_what_is_not_a_file_is_one_clear_line(tmp_path, make, message):
    path = tmp_path / "x"
    if make == "folder":
        path.mkdir()
    else:
        os.symlink(tmp_path / "y", path)
        os.symlink(path, tmp_path / "y")
    with pytest.raises(DataError, match=message):
        read_input_bytes(path, max_bytes=100)


def test_what_is_read_becomes_an_input_of_the_transaction(tmp_path):
    source = tmp_path / "model.json"
    source.write_text("{}")
    with pytest.raises(OutputPathError, match="is the input"), output_transaction():
        read_input_bytes(source, max_bytes=100)
        write_text_atomic(source, "replaced")
    assert source.read_text() == "{}"
