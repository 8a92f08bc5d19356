"""A Rust panic inside a binding call surfaces as ``frogtongue.InternalError`` (an ``Exception``,
unlike pyo3's ``PanicException``) and never aborts the interpreter.

The panics come from ``frogtongue._native._panic_for_tests`` (test-only), which panics inside the
two guards every binding call goes through: ``guarded`` (GIL held) and ``detached`` (GIL
released).
"""

from __future__ import annotations

import subprocess
import sys
import threading

import pytest

import frogtongue
from frogtongue import _native


@pytest.mark.parametrize("where", ["guarded", "detached"])
def test_a_panic_in_a_binding_call_is_an_internal_error_and_the_interpreter_goes_on(where):
    with pytest.raises(frogtongue.InternalError, match=rf"deliberate test panic \({where}\)") as e:
        _native._panic_for_tests(where)
    assert isinstance(e.value, frogtongue.FrogtongueError) and isinstance(e.value, Exception)
    assert "please report" in str(e.value)
    # The native module still works after the panic.
    r = frogtongue.Plant.preset().simulate(0.05)
    assert r.time_s.size > 1


def test_panics_in_eight_threads_at_once_are_each_an_internal_error():
    errors: list = []

    def call(i):
        try:
            _native._panic_for_tests("detached" if i % 2 else "guarded")
        except Exception as exc:  # noqa: BLE001 - the point: an Exception, not a BaseException
            errors.append(type(exc))

    threads = [threading.Thread(target=call, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == [frogtongue.InternalError] * 8


def test_a_panic_never_aborts_the_process():
    code = ("import frogtongue\nfrom frogtongue import _native\n"
            "for w in ('guarded', 'detached') * 3:\n"
            "    try:\n        _native._panic_for_tests(w)\n"
            "    except frogtongue.InternalError:\n        pass\n"
            "print('alive', frogtongue.Plant.preset().simulate(0.02).time_s.size)\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("alive "), done.stdout


def test_an_unknown_panic_site_is_an_input_error():
    with pytest.raises(frogtongue.InputError, match="where_"):
        _native._panic_for_tests("nowhere")
