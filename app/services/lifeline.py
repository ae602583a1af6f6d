"""Worker processes that end with the server (no heavy imports: the grader's child uses it).

A ``kill -9`` of the server leaves its ``spawn`` children running — a pool worker blocked
on its call queue, a grading child inside a long ``simplify`` — each holding hundreds of
megabytes. :func:`exit_with_parent` ends such a child once its parent is gone.
"""

from __future__ import annotations

import os
import threading
import time


def exit_with_parent(poll: float = 1.0) -> threading.Thread:
    """End this process when the one that started it is gone.

    A daemon thread checks the parent pid every ``poll`` seconds; once the process has
    been handed to another parent (the server died), it exits at once.

    Returns
    -------
    threading.Thread
        The watching thread (already started).
    """
    parent = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(poll)
            if os.getppid() != parent:
                os._exit(0)

    thread = threading.Thread(target=watch, name="exit-with-parent", daemon=True)
    thread.start()
    return thread
