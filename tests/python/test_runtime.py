"""GIL release, Ctrl-C and reference counting."""
import os
import resource
import subprocess
import sys
import textwrap
import threading
import time
import tracemalloc

import qlasim


def long_circuit(n=18, layers=60):
    c = qlasim.Circuit(n)
    for _ in range(layers):
        for q in range(n):
            c.h(q)
    return c


def test_simulate_releases_the_gil():
    c = long_circuit()
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    time.sleep(0.05)
    start = time.perf_counter()
    qlasim.simulate(c)
    end = time.perf_counter()
    stop.set()
    t.join()
    during = [x for x in ticks if start + 0.02 < x < end - 0.02]
    assert end - start > 0.1, "the circuit is too short to tell"
    # with the GIL held for the whole call the other thread could not tick at all
    assert len(during) >= 10, (len(during), end - start)


def run_python(code):
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env,
                          timeout=120)


def test_ctrl_c_interrupts_simulate_and_learn():
    p = run_python("""
        import os, signal, threading, time
        import qlasim
        c = qlasim.Circuit(22)
        for _ in range(400):
            for q in range(22):
                c.h(q)
        def interrupt():
            time.sleep(0.5)
            os.kill(os.getpid(), signal.SIGINT)
        for call in (lambda: qlasim.simulate(c),
                     lambda: qlasim.qla.learn("paper13", ["qla", "qla-phase"], episodes=100000, seeds=50)):
            threading.Thread(target=interrupt).start()
            t0 = time.perf_counter()
            try:
                call()
                print("not interrupted")
            except KeyboardInterrupt:
                print("interrupted after %.1f s" % (time.perf_counter() - t0))
        r = qlasim.simulate(qlasim.Circuit(2).h(0).cx(0, 1))
        print("after", list(r.probabilities))
    """)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) == 3 and lines[0].startswith("interrupted") and lines[1].startswith("interrupted"), p.stdout
    assert all(float(line.split()[2]) < 5 for line in lines[:2]), p.stdout
    assert lines[2] == "after [0.4999999999999999, 0.0, 0.0, 0.4999999999999999]" or lines[2].startswith("after [0.4999"), p.stdout


def rss_kib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * (resource.getpagesize() // 1024)


def test_no_leak_over_100k_calls():
    c = qlasim.Circuit(2, 2).h(0).cx(0, 1).measure(0, 0).measure(1, 1)

    def calls(n):
        for i in range(n):
            r = qlasim.simulate(c, shots=4, seed=i)
            r.state.amplitudes()
            r.probabilities
            r.counts
            list(c)

    calls(10_000)  # warm up allocator pools
    tracemalloc.start()
    before_py = tracemalloc.get_traced_memory()[0]
    before = rss_kib()
    calls(100_000)
    grown = rss_kib() - before
    grown_py = tracemalloc.get_traced_memory()[0] - before_py
    tracemalloc.stop()
    # one leaked StateVector, Result or array per call would be over 10 MiB
    assert grown < 2048, f"RSS grew by {grown} KiB over 1e5 calls"
    assert grown_py < 100_000, f"Python heap grew by {grown_py} bytes over 1e5 calls"
