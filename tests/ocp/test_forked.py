"""A call in a forked child: its text streamed line by line, its result, its end."""

from __future__ import annotations

import sys
import threading
import time

import numpy as np
import pytest

from liftsim.ocp.strategy import forked

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="forks on Linux only")


def _messages(child: forked.Child) -> list[tuple[str, object]]:
    out = []
    while True:
        message = child.read()
        if message is None:
            return out
        out.append(message)
        if message[0] == "result":
            return out


def test_text_arrives_a_line_at_a_time_and_then_the_result():
    def call():
        for k in range(3):
            sys.stdout.write(f"row {k}")  # pieces, as CasADi writes them
            sys.stdout.write(" done\n")
        return {"x": np.arange(4.0), "f": 1.5}

    messages = _messages(forked.Child(call))
    assert [m[1] for m in messages[:-1]] == [f"row {k} done\n" for k in range(3)]
    kind, value = messages[-1]
    assert kind == "result" and value["f"] == 1.5
    np.testing.assert_array_equal(value["x"], np.arange(4.0))


def test_an_error_in_the_child_reaches_the_parent():
    def call():
        raise ValueError("no such stage")

    with pytest.raises(RuntimeError, match="ValueError: no such stage"):
        _messages(forked.Child(call))


def test_a_killed_child_ends_without_a_result():
    child = forked.Child(lambda: time.sleep(30))
    start = time.perf_counter()
    child.kill()
    assert child.read() is None and child.ended is not None
    assert time.perf_counter() - start < 5
    forked.collect(block=True)
    assert child.pid not in forked._unreaped


def test_ready_names_the_child_that_has_something_to_say():
    slow = forked.Child(lambda: time.sleep(30))
    quick = forked.Child(lambda: 7)
    try:
        assert forked.ready([slow, quick], timeout=10) == [quick]
        assert quick.read() == ("result", 7)
    finally:
        slow.kill()


def test_no_fork_while_another_thread_runs():
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait, daemon=True)
    thread.start()
    try:
        assert not forked.usable()
    finally:
        stop.set()
        thread.join()
