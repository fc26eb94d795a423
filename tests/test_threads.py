"""oe.solve from several threads of one process: every thread's answer equals a serial solve's and the closed form.

The solves run in a subprocess, so that a crash (a CasADi Function with memory, such as Ipopt's solver or a cvodes
integrator, called from two threads at once) fails the test instead of killing pytest."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import threading

import casadi as ca
import numpy as np

from conftest import PROBLEMS, ROOT
from ocp_elastica import cache, integrate
from ocp_elastica import equations as eq
from ocp_elastica.stiffness import Profile
from test_sweep import exact_energy

THREADS = 4
ROUNDS = 3  # solves per thread: the unfixed code crashed in every run of 3 rounds

SCRIPT = textwrap.dedent("""
    import json, sys, threading
    import ocp_elastica as oe

    base = oe.load_problem(sys.argv[1])
    threads, rounds = int(sys.argv[2]), int(sys.argv[3])
    amplitudes = [0.2 + 0.1 * i for i in range(threads)]
    # serial first: the structure's solver and integrators are built (and kept in memory) before the threads
    serial = [oe.solve(base.replace(stiffness__amplitude=a)).energy for a in amplitudes]
    threaded = [[] for _ in amplitudes]

    def work(i):
        for _ in range(rounds):
            threaded[i].append(oe.solve(base.replace(stiffness__amplitude=amplitudes[i])).energy)

    workers = [threading.Thread(target=work, args=(i,)) for i in range(threads)]
    for t in workers:
        t.start()
    for t in workers:
        t.join()
    print(json.dumps({"amplitudes": amplitudes, "serial": serial, "threaded": threaded}))
""")


def test_concurrent_solves_in_threads_match_serial_solves():
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OCP_ELASTICA_CACHE": "off"}
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(PROBLEMS / "paper_planar_3fold_k1.toml"), str(THREADS),
                        str(ROUNDS)], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, f"exit {r.returncode} (a negative one is the signal that killed it)\n{r.stderr[-3000:]}"
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert [len(e) for e in out["threaded"]] == [ROUNDS] * THREADS  # no thread died of an exception
    for a, serial, threaded in zip(out["amplitudes"], out["serial"], out["threaded"]):
        # the same NLP from the same start: the same iterates, up to the last bits of the summation order
        np.testing.assert_allclose(threaded, serial, rtol=1e-12, atol=0)
        # and the closed form (NOTES.md), to the accuracy the certificate promises at this tolerance
        np.testing.assert_allclose(serial, exact_energy(a), rtol=1e-9)


INTEGRATE = textwrap.dedent("""
    import json, sys, threading
    import numpy as np
    from ocp_elastica import equations as eq
    from ocp_elastica.integrate import integrate
    from ocp_elastica.stiffness import Profile

    threads, rounds = int(sys.argv[1]), int(sys.argv[2])
    grid = np.linspace(0.0, 12.0, 400)
    cases = [(Profile("sinusoid", (0.3 + 0.1 * i, 1.5, 0.0, 1.0)), np.array([0.2 * i, 0.1, 0.5 + 0.1 * i]))
             for i in range(threads)]
    run = lambda i: integrate(eq.planar_el_rhs_packed, 3, cases[i][0], cases[i][1], np.zeros(3), grid)
    serial = [run(i) for i in range(threads)]  # builds the integrator the threads would share
    differ = [0] * threads  # rounds whose curve is not the serial one, or that raised (cvodes failed)

    def work(i):
        for _ in range(rounds):
            try:
                differ[i] += int(not np.array_equal(run(i), serial[i]))
            except RuntimeError:
                differ[i] += 1

    workers = [threading.Thread(target=work, args=(i,)) for i in range(threads)]
    for t in workers:
        t.start()
    for t in workers:
        t.join()
    print(json.dumps(differ))
""")


def test_integrations_in_threads_give_each_thread_its_own_answer():
    # the certificate's cvodes integrators are kept per right-hand side, profile kind and grid: threads that
    # shared one crashed the process, got another thread's curve or a cvodes failure
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OCP_ELASTICA_CACHE": "off"}
    r = subprocess.run([sys.executable, "-c", INTEGRATE, str(THREADS), "150"], env=env, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, f"exit {r.returncode} (a negative one is the signal that killed it)\n{r.stderr[-3000:]}"
    assert json.loads(r.stdout.strip().splitlines()[-1]) == [0] * THREADS  # bit for bit the serial integration


def _in_thread(call):
    """``call()`` run in a new thread; its result."""
    out = []
    worker = threading.Thread(target=lambda: out.append(call()))
    worker.start()
    worker.join()
    return out[0]


def test_a_solver_from_memory_is_never_another_threads():
    x = ca.MX.sym("x", 2)
    nlp = {"x": x, "f": ca.sumsqr(x - 1)}
    options = {"print_time": False, "ipopt": {"print_level": 0, "sb": "yes"}}
    cache.clear_memory()
    try:
        mine, _ = cache.cached_nlpsol("threads", nlp, options, None)
        again, info = cache.cached_nlpsol("threads", nlp, options, None)
        theirs, their_info = _in_thread(lambda: cache.cached_nlpsol("threads", nlp, options, None))
    finally:
        cache.clear_memory()
    assert again is mine and info["source"] == "memory"
    assert theirs is not mine and their_info["source"] == "built"


def test_an_integrator_is_never_shared_between_threads():
    grid = np.linspace(0.0, 1.0, 7)  # a grid of its own: no other test's integrator
    profile, k = Profile("sinusoid", (0.3, 1.5, 0.0, 1.0)), np.array([0.1, 0.2, 0.5])
    run = lambda: integrate.integrate(eq.planar_el_rhs_packed, 3, profile, k, np.zeros(3), grid)
    built = lambda: sum(np.array_equal(base, grid) for _, base, _ in integrate._shared)  # integrators kept for it
    before = built()
    first = run()
    np.testing.assert_array_equal(run(), first)
    assert built() == before + 1  # the thread's second integration reuses its integrator
    np.testing.assert_array_equal(_in_thread(run), first)
    assert built() == before + 2  # another thread builds its own
