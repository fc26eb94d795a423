"""oe.solve from several threads of one process: every thread's answer equals a serial solve's and the closed form.

The solves run in a subprocess, so that a crash (a CasADi Function with memory, such as Ipopt's solver or a cvodes
integrator, called from two threads at once) fails the test instead of killing pytest."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np

from conftest import PROBLEMS, ROOT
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
