"""Operator keys on Windows: the console's key presses (msvcrt) become the same events as on a POSIX terminal."""
import sys
import time
import types
from collections import deque

from drillrig.acquisition.cli import keyboard_markers


class _Console(types.ModuleType):
    """msvcrt's kbhit/getwch over a queue of key presses (what a Windows console delivers)."""

    def __init__(self, keys: str):
        super().__init__("msvcrt")
        self.keys = deque(keys)

    def kbhit(self):
        return bool(self.keys)

    def getwch(self):
        return self.keys.popleft()


class _ConsoleStdin:
    closed = False

    def isatty(self):
        return True

    def fileno(self):   # termios would need it: the Windows path must not touch it
        raise AssertionError("the Windows path read the stream instead of the console")


def test_keys_from_the_windows_console_become_events(monkeypatch):
    console = _Console("lrmrow 3 stone\rq")           # Enter arrives as \r on the console
    monkeypatch.setattr(sys, "platform", "win32")
    monkeypatch.setitem(sys.modules, "msvcrt", console)
    monkeypatch.setitem(sys.modules, "termios", None)  # importing it would fail, as on Windows
    marks, stops = [], []

    class Rec:
        def add_marker(self, kind, message=""):
            marks.append((kind, message))

        def request_stop(self):
            stops.append(True)

    with keyboard_markers(Rec(), stdin=_ConsoleStdin()) as active:
        assert active
        deadline = time.monotonic() + 5
        while (len(marks) < 3 or not stops) and time.monotonic() < deadline:
            time.sleep(0.02)
    assert marks == [("row_units_lowered", "operator: row units lowered"),
                     ("row_units_raised", "operator: row units raised"), ("marker", "operator: row 3 stone")]
    assert stops == [True] and not console.keys
