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


def layers(n, count):
    """H on every qubit, then cz on neighbour pairs: layers that fusion cannot merge away."""
    c = qlasim.Circuit(n)
    for _ in range(count):
        for q in range(n):
            c.h(q)
        for q in range(0, n - 1, 2):
            c.cz(q, q + 1)
    return c


def long_circuit(n=18, seconds=0.3):
    """H layers on n qubits, doubled until one run takes `seconds` here (the machine is shared and noisy)."""
    count = 4
    while True:
        c = layers(n, count)
        t0 = time.perf_counter()
        qlasim.simulate(c)
        if time.perf_counter() - t0 >= seconds:
            return c
        count *= 2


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
    assert len(during) >= 3, (len(during), end - start)


def run_python(code):
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, env=env,
                          timeout=120)


def test_ctrl_c_interrupts_simulate_and_learn():
    # The circuit is doubled until one run takes 2 s here (a fixed size was once fast enough to
    # finish before the signal came: cache-blocked plans run these layers in few passes).
    p = run_python("""
        import os, signal, threading, time
        import qlasim
        def layers(count):  # h and cz layers: fusion cannot merge them away
            c = qlasim.Circuit(22)
            for _ in range(count):
                for q in range(22):
                    c.h(q)
                for q in range(0, 21, 2):
                    c.cz(q, q + 1)
            return c
        count = 250
        while True:
            c = layers(count)
            t0 = time.perf_counter()
            qlasim.simulate(c)
            if time.perf_counter() - t0 >= 2.0:
                break
            count *= 2
        def interrupt():
            time.sleep(0.3)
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
        print("after", [round(float(x), 12) for x in r.probabilities])
    """)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert len(lines) == 3 and lines[0].startswith("interrupted") and lines[1].startswith("interrupted"), p.stdout
    assert all(float(line.split()[2]) < 5 for line in lines[:2]), p.stdout
    assert lines[2] == "after [0.5, 0.0, 0.0, 0.5]", p.stdout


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
    before = rss_kib()
    calls(100_000)
    grown = rss_kib() - before
    # one leaked StateVector (64 bytes), Result, array or Gate per call would be over 6 MiB
    assert grown < 2048, f"RSS grew by {grown} KiB over 1e5 calls"
    # Python objects, traced (tracemalloc slows every allocation down, hence fewer calls)
    tracemalloc.start()
    calls(1_000)
    before_py = tracemalloc.get_traced_memory()[0]
    calls(10_000)
    grown_py = tracemalloc.get_traced_memory()[0] - before_py
    tracemalloc.stop()
    assert grown_py < 10_000, f"Python heap grew by {grown_py} bytes over 1e4 calls"
