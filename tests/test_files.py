"""Writes respect what is at the target (mrac_lesson.files): whole-or-nothing for a regular file or a new path,
written directly (never replaced by a file) to a pipe, a device or standard output, and a failed write raises."""

import os
import stat
import subprocess
import sys
import threading

import pytest

from mrac_lesson.files import atomic_output, write_atomically


def test_a_regular_file_is_replaced_whole(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(target) as fh:
            fh.write("half")
            raise RuntimeError("interrupted")
    assert target.read_text() == "old" and os.listdir(tmp_path) == ["out.csv"]
    write_atomically(target, "new")
    assert target.read_text() == "new"


def test_a_named_pipe_is_written_into_not_replaced(tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(open(fifo).read()))
    reader.start()
    write_atomically(fifo, "through the pipe\n")
    reader.join(timeout=10)
    assert received == ["through the pipe\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode), "the pipe must still be a pipe"


def test_a_device_is_written_into_and_a_full_one_fails():
    write_atomically("/dev/null", "discarded")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode), "/dev/null must stay a device"
    if os.path.exists("/dev/full"):
        with pytest.raises(OSError) as info:
            write_atomically("/dev/full", "x" * 100_000)
        assert info.value.filename == "/dev/full"
        assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


@pytest.mark.parametrize("target", ["-", "/dev/stdout"])
def test_standard_output_is_written_as_it_is(target):
    code = f"from mrac_lesson.files import write_atomically; write_atomically({target!r}, 'to stdout\\n')"
    reply = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert reply.returncode == 0 and reply.stdout == "to stdout\n", reply.stderr
