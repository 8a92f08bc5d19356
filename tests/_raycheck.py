"""Shared by the Ray tests: a fixture that fails a test which leaves Ray processes behind."""

import os
import pathlib
import time

import pytest

#: Substrings of the command lines of a local Ray's processes (GCS, raylet, workers, agents).
RAY_MARKERS = ("gcs_server", "raylet", "default_worker.py", "ray::", "dashboard/agent.py", "log_monitor.py",
               "runtime_env/agent")


def ray_processes() -> set:
    """PIDs of the Ray processes on this machine (read from /proc)."""
    found = set()
    for p in pathlib.Path("/proc").iterdir():
        if not p.name.isdigit() or int(p.name) == os.getpid():
            continue
        try:
            cmd = (p / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if any(m in cmd for m in RAY_MARKERS):
            found.add(int(p.name))
    return found


@pytest.fixture()
def no_ray_left():
    """Run the test, shut down any Ray it left initialized, then require its processes gone."""
    import ray

    before = ray_processes()
    yield
    was_up = ray.is_initialized()
    ray.shutdown()
    deadline = time.monotonic() + 20.0
    while (left := ray_processes() - before) and time.monotonic() < deadline:
        time.sleep(0.25)
    assert not was_up, "the code under test left Ray initialized"
    assert not left, f"Ray processes left behind: {sorted(left)}"
