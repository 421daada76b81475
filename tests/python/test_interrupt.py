"""Long calls release the GIL, and Ctrl-C raises KeyboardInterrupt within a second."""

import os
import signal
import subprocess
import sys
import threading
import time

import pytest

import lambert

CHILD = r"""
import sys, lambert
what = sys.argv[1]
scene = lambert.load_scene("furnace_box")
patches = scene.mesh(max_edge=0.05)
print("started", flush=True)
try:
    if what == "form_factors":
        lambert.form_factors(patches, samples=1024)
    elif what == "radiosity":
        lambert.radiosity(patches, solver="stochastic-jacobi", rays=10**10)
    else:
        lambert.path_trace(scene, spp=1 << 20)
    print("finished", flush=True)
except KeyboardInterrupt:
    print("KeyboardInterrupt", flush=True)
# The library works again afterwards (the interrupt flag is down).
F, E = lambert.form_factors(scene.mesh(max_edge=0.5))
print("again", F.shape[0], flush=True)
"""


@pytest.mark.parametrize("what", ["form_factors", "radiosity", "path_trace"])
def test_ctrl_c_raises_keyboard_interrupt_within_a_second(what):
    child = subprocess.Popen([sys.executable, "-c", CHILD, what], stdout=subprocess.PIPE, text=True, env=os.environ)
    try:
        assert child.stdout.readline().strip() == "started"
        time.sleep(0.5)  # well inside the call, which runs for minutes
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        line = child.stdout.readline().strip()
        latency = time.monotonic() - sent
        assert line == "KeyboardInterrupt"
        assert latency < 1.0, f"KeyboardInterrupt {latency:.2f} s after SIGINT"
        assert child.stdout.readline().strip() == "again 24"
        assert child.wait(timeout=30) == 0
    finally:
        child.kill()
        child.wait()


def test_a_long_call_releases_the_gil():
    patches = lambert.load_scene("furnace_box").mesh(max_edge=0.1)
    worker = threading.Thread(target=lambda: lambert.form_factors(patches, method="rays", samples=4096, threads=1))
    count = 0
    worker.start()
    start = time.monotonic()
    while worker.is_alive():
        count += 1
    elapsed = time.monotonic() - start
    worker.join()
    # Pure Python ran all the while: millions of iterations a second with the GIL free, a handful
    # (at each of Python's 5 ms switch intervals) if the call held it.
    assert elapsed > 0.2, "the call was too short to tell"
    assert count / elapsed > 1e5, f"{count} iterations in {elapsed:.2f} s"
