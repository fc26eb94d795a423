"""The coarse descent of a cold 3-D minimize solve (ocp_elastica/descent.py): it lands on the minimiser that
the direct solve on the problem's mesh reaches from the same guess (the independent truth here: the same NLP
solved by Ipopt from the guess, no descent), the problem's mesh then only polishes, its cost is in the
reported timings, and it is skipped or harmless where it does not apply."""

import math
import os
import time

import numpy as np
import pytest

import ocp_elastica as oe
from ocp_elastica import descent
from ocp_elastica.cli import _summary
from ocp_elastica.curves import geometry_for
from ocp_elastica.refinement import fresh_step, in_family

os.environ.setdefault("OCP_ELASTICA_CACHE", "off")


def load(name, **changes):
    problem = oe.load_problem(f"problems/{name}.toml")
    return problem.replace(**changes) if changes else problem


@pytest.mark.parametrize("name", ["paper_3d_right_minimize", "closed3d_gaussian_bumps", "rod3d_twisted_ends"])
def test_descent_lands_on_the_direct_minimiser(name):
    problem = load(name)
    direct = oe.Solver(problem).solve()  # a bare Solver never descends: Ipopt from the guess on the fine mesh
    _, sol = fresh_step(problem, None, None)
    assert direct.status == sol.status == "solved"
    # both converged to Ipopt's tol 1e-12 on the same NLP: the energies of one minimiser agree to ~1e-14
    assert sol.energy == pytest.approx(direct.energy, rel=1e-11)
    scale = max(np.max(np.abs(np.hstack([direct.multipliers[k] for k in ("a", "b")]))), 1e-300)
    for key in ("a", "b"):
        got, want = (np.asarray(m[key], dtype=float) for m in (sol.multipliers, direct.multipliers))
        if in_family(problem.to_dict()):  # the rod turns freely about its chord e₁: compare what it leaves fixed
            got, want = (np.array([v[0], np.linalg.norm(v)]) for v in (got, want))
        assert np.allclose(got, want, rtol=0, atol=1e-8 * scale), key
    record = sol.solver["descent"]
    assert record["converged"] and (record["intervals"], record["degree"]) == descent.COARSE
    # the problem's mesh only polishes: a handful of iterations against the direct solve's tens
    assert sol.solver["iterations"] <= 6 < direct.solver["iterations"]
    assert record["energy"] == pytest.approx(sol.energy, rel=1e-3)  # the coarse curve is in the same basin


def test_the_paper_example_lands_on_a_stable_minimum_in_a_polish():
    """The 3-D "right" example: 138 Ipopt iterations from the guess on 80 × 5 without the descent; with it the
    80 × 5 mesh takes a few, and the stability index certifies a minimum (index 0)."""
    sol = oe.solve(load("paper_3d_right_minimize", solver__stability=True))
    assert sol.status == "solved"
    assert sol.stability["index"] == 0 and sol.stability["stable"]
    assert sol.stability["eigenvalues"][0] > 0.1  # well away from a degenerate minimum (3.13 measured)
    assert sol.mesh["history"][0]["iterations"] <= 6
    assert sol.solver["descent"]["iterations"] > 0


def test_the_descent_is_in_the_reported_cost(tmp_path, capsys):
    problem = load("rod3d_twisted_ends")
    coarse = descent.basin(problem)
    assert coarse is not None and descent.start(coarse) is coarse[0]
    solver = oe.Solver(problem, start=coarse[0])
    alone = solver.solve()
    sol = descent.credited(alone, coarse)
    spent = coarse[1].solver
    assert sol.solver["build_seconds"] == pytest.approx(alone.solver["build_seconds"] + spent["build_seconds"])
    assert sol.solver["solve_seconds"] == pytest.approx(alone.solver["solve_seconds"] + spent["solve_seconds"])
    assert sol.solver["descent"]["seconds"] == pytest.approx(spent["build_seconds"] + spent["solve_seconds"])
    assert sol.solver["descent"]["iterations"] == spent["iterations"] > 0
    assert sol.energy == alone.energy and sol.status == alone.status
    sol.save(tmp_path / "rod.json")
    assert oe.Solution.load(tmp_path / "rod.json").solver["descent"] == sol.solver["descent"]
    _summary(sol, [], quiet=False)
    _summary(alone, [], quiet=False)
    lines = [line for line in capsys.readouterr().out.splitlines() if line.lstrip().startswith("Ipopt ")]
    assert lines[0].endswith(f"{alone.solver['iterations']} iterations, after a descent of {spent['iterations']} "
                             f"on 16 intervals × degree 4")
    assert lines[1].endswith(f"{alone.solver['iterations']} iterations")


def test_a_descent_that_does_not_converge_leaves_the_guess(monkeypatch):
    problem = load("rod3d_free_tangent")
    direct = oe.Solver(problem).solve()
    monkeypatch.setattr(descent, "OPTIONS", {**descent.OPTIONS, "max_iter": 1})
    _, sol = fresh_step(problem, None, None)
    record = sol.solver["descent"]
    assert record["iterations"] == 1 and not record["converged"]
    assert record["ipopt_status"] == "Maximum_Iterations_Exceeded"
    # the fine solve ran from the guess, exactly as without a descent
    assert sol.solver["iterations"] == direct.solver["iterations"]
    assert sol.energy == pytest.approx(direct.energy, rel=1e-14)


@pytest.mark.parametrize("name, changes, applies", [
    ("paper_3d_right_minimize", {}, True),
    ("rod3d_twisted_ends", {}, True),
    ("holonomy_circle_constant", {}, False),            # closed, constant ϱ: the coarse NLP is degenerate
    ("holonomy_torus_knot", {}, False),
    ("paper_3d_right_stationary", {}, False),           # stationary mode: Newton's polish
    ("paper_3d_right_minimize", {"solver__intervals": 8}, False),  # 8 × 5 is not 2 × 16 × 4 points
    ("paper_planar_3fold_k1", {}, False),               # planar: a few iterations from the guesses
    ("figure_eight", {}, False),
])
def test_where_the_descent_applies(name, changes, applies):
    problem = load(name, **changes)
    assert descent.applies(problem, geometry_for(problem)) is applies
    if not applies:
        assert descent.basin(problem) is None


def test_the_switch(monkeypatch):
    problem = load("paper_3d_right_minimize")
    monkeypatch.setattr(descent, "ENABLED", False)
    assert not descent.applies(problem, geometry_for(problem))
    assert descent.basin(problem) is None
    sol = oe.Solver(load("rod3d_free_tangent")).solve()
    assert descent.credited(sol, None) is sol and "descent" not in sol.solver


DESCENDING = ["paper_3d_right_minimize", "closed3d_gaussian_bumps", "rod3d_twisted_ends", "rod3d_clamped_clamped",
              "rod3d_free_tangent"]


def _whole(problem, enabled: bool):
    descent.ENABLED = enabled
    try:
        t0 = time.perf_counter()
        sol = oe.solve(problem)
        return sol, time.perf_counter() - t0
    finally:
        descent.ENABLED = True


@pytest.mark.benchmark
def test_descent_benchmark(capsys):
    """Prints the README's rows (one run, interleaved, medians of 3): the whole oe.solve (refinement, estimate,
    certificate; cache off, no plot) of every shipped problem the descent applies to, without and with it;
    then where the 3-D example lands from other coarse meshes."""
    rows = ["| problem | without: s | Ipopt iterations | with: s | iterations (descent + problem's mesh) | "
            "energy difference (relative) | speed-up |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for name in DESCENDING:
        problem = load(name)
        runs = {False: [], True: []}
        for _ in range(3):
            for enabled in (False, True):
                runs[enabled].append(_whole(problem, enabled))
        (before, _), (after, _) = runs[False][0], runs[True][0]
        t_before = float(np.median([t for _, t in runs[False]]))
        t_after = float(np.median([t for _, t in runs[True]]))
        its = before.mesh["history"][0]["iterations"]
        fine, coarse = after.mesh["history"][0]["iterations"], after.solver["descent"]["iterations"]
        rows.append(f"| `{name}` | {t_before:.3f} | {its} | {t_after:.3f} | {coarse} + {fine} = {coarse + fine} | "
                    f"{abs(after.energy - before.energy) / before.energy:.1e} | {t_before / t_after:.2f} |")
        assert after.status == before.status == "solved"
    problem = load("paper_3d_right_minimize")
    direct = oe.Solver(problem).solve().energy
    rows += ["", "| descent mesh | options | descent iterations | energy on 80 × 5 | same minimiser |",
             "| --- | --- | --- | --- | --- |"]
    for intervals in (12, 14, 16, 20, 24, 28):
        for options in (descent.OPTIONS, {}):
            coarse = oe.Solver(problem.replace(solver__intervals=intervals, solver__degree=4), ipopt_options=options)
            csol = coarse.solve()
            fine = oe.Solver(problem, start=coarse if csol.status != "not_converged" else None).solve()
            rows.append(f"| {intervals} × 4 | {options or 'geometry defaults'} | {csol.solver['iterations']} | "
                        f"{fine.energy:.10f} | {abs(fine.energy - direct) <= 1e-11 * direct} |")
    with capsys.disabled():
        print("\n" + "\n".join(rows))


def _projected(fg, jac, w, steps=8):
    """``w`` moved onto the equality rows g = 0 by Gauss–Newton steps of least norm, and the steps taken (None:
    not feasible to 1e-9 after ``steps``)."""
    for k in range(steps + 1):
        f, c = fg(w)
        if np.abs(c).max() < 1e-9:
            return w, k
        A = jac(w)
        w = w - A.T @ np.linalg.solve(A @ A.T, c)
    return w, None


@pytest.mark.benchmark
def test_saddle_escape_benchmark(capsys):
    """Issue 10's idea of leaving the saddle along negative curvature, measured: on the descent's mesh, from the
    guess made feasible, a step along each of the two lowest eigenvectors of the reduced Hessian (both signs,
    max-norm t), projected back onto the constraints (the curvilinear step: the projection is its second-order
    correction), then the descent's Ipopt from there and the polish on 80 × 5. Prints the energy reached by the
    step, Ipopt's iterations and the minimiser each start lands on (choosing the sign and t by the energy: the
    row of least energy)."""
    import casadi as ca
    from ocp_elastica.inertia import one_blas_thread

    problem = load("paper_3d_right_minimize")
    coarse_problem = problem.replace(solver__intervals=descent.COARSE[0], solver__degree=descent.COARSE[1],
                                     solver__refine=False, solver__stability=False)
    solver = oe.Solver(coarse_problem, ipopt_options=descent.OPTIONS)
    nlp, _, derivatives = solver._own_nlp
    p = np.concatenate([solver.rho_points, solver.model.boundary_params])
    n_eq = nlp["g"].numel() - solver.model.n_branch
    values = ca.Function("fg", [nlp["x"], nlp["p"]], [nlp["f"], nlp["g"]])
    gradient = ca.Function("grad", [nlp["x"], nlp["p"]], [ca.gradient(nlp["f"], nlp["x"])])

    def fg(w):
        f, g = values(w, p)
        return float(f), np.asarray(g).ravel()[:n_eq]

    def jac(w):
        return np.asarray(derivatives["jac_g"](w, p)[1].full())[:n_eq]

    direct = oe.Solver(problem).solve().energy
    rows = ["| start | energy (scaled) | projection steps | descent iterations | then on 80 × 5 | B | same minimiser |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    with one_blas_thread():
        t0 = time.perf_counter()
        w, restored = _projected(fg, jac, solver._initial_w())
        assert restored is not None
        A = jac(w)
        Q, R = np.linalg.qr(A.T, mode="complete")
        Y, Z = Q[:, :n_eq], Q[:, n_eq:]
        lam = -np.linalg.solve(R[:n_eq], Y.T @ np.asarray(gradient(w, p)).ravel())
        upper = np.asarray(derivatives["hess_lag"](w, p, 1.0, np.concatenate(
            [lam, np.zeros(solver.model.n_branch)])).full())
        eig, vec = np.linalg.eigh(Z.T @ (upper + np.triu(upper, 1).T) @ Z)
        eigen_seconds = time.perf_counter() - t0
        assert eig[0] < 0  # the guess is a saddle of the coarse NLP too (its index on 80 × 5 is ≥ 1)
        starts = [("guess, made feasible", w, restored)]
        for j in (0, 1):
            z = Z @ vec[:, j] / np.abs(Z @ vec[:, j]).max()
            for sign in (1, -1):
                for t in (1.0, 4.0, 8.0, 16.0):
                    moved, steps = _projected(fg, jac, w + sign * t * z, steps=20)
                    if steps is not None:
                        starts.append((f"eigenvector {j}, {'+' if sign > 0 else '−'}{t:g}", moved, steps))
        search_seconds = time.perf_counter() - t0 - eigen_seconds
    for label, start, steps in starts:
        coarse = oe.Solver(coarse_problem, ipopt_options=descent.OPTIONS)
        coarse._start_w = start  # the descent's NLP from this point instead of the guess
        csol = coarse.solve()
        fine = oe.Solver(problem, start=coarse if csol.status != "not_converged" else None).solve()
        rows.append(f"| {label} | {fg(start)[0]:.4f} | {steps} | {csol.solver['iterations']} | "
                    f"{fine.solver['iterations']} | {fine.energy:.10f} | {abs(fine.energy - direct) <= 1e-11 * direct} |")
    with capsys.disabled():
        print(f"\nlowest reduced-Hessian eigenvalues at the feasible guess: {np.array2string(eig[:4], precision=3)}; "
              f"eigen-analysis {eigen_seconds:.2f} s, projected steps {search_seconds:.2f} s")
        print("\n".join(rows))


class _Iterates:
    """Ipopt's ``iteration_callback``: records every iterate (w, scaled energy, λ_g, g) of the solve it is given
    to (iteration 0 is the start)."""

    def __init__(self):
        import casadi as ca

        self.seen = []
        recorder = self

        class Callback(ca.Callback):
            def __init__(self, nx, ng, npar):
                ca.Callback.__init__(self)
                self.sizes = {"x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "lam_p": npar}
                self.construct("iterates", {})

            def get_n_in(self):
                return ca.nlpsol_n_out()

            def get_n_out(self):
                return 1

            def get_name_in(self, i):
                return ca.nlpsol_out(i)

            def get_name_out(self, i):
                return "ret"

            def get_sparsity_in(self, i):
                name = ca.nlpsol_out(i)
                return ca.Sparsity.scalar() if name == "f" else ca.Sparsity.dense(self.sizes[name])

            def eval(self, arg):
                x, f, g, _, lam_g = (np.asarray(a, dtype=float).ravel().copy() for a in arg[:5])
                recorder.seen.append((x, float(f[0]), lam_g, g))
                return [0]

        self.callback_class = Callback

    def patch(self, monkeypatch):
        """Every Ipopt solver built from now on (no cache) reports its iterates here."""
        import casadi as ca
        import importlib

        solve_module = importlib.import_module("ocp_elastica.solve")
        kept = []

        def built(name, nlp, options, directory, **_):
            callback = self.callback_class(nlp["x"].numel(), nlp["g"].numel(), nlp["p"].numel())
            kept.append(callback)
            return ca.nlpsol(name, "ipopt", nlp, {**options, "iteration_callback": callback}), {"source": "built"}

        monkeypatch.setattr(solve_module, "cached_nlpsol", built)


def _iterate_file(coarse, w, lam, path, samples=4001):
    """Iterate ``w`` (multipliers ``lam``) of the descent's Solver as a solution file: its collocation polynomials
    (not a reconstruction, which assumes a stationary curve) and the constants of its continuity multipliers."""
    import json
    from ocp_elastica.trajectory import Trajectory

    raw = Trajectory.from_nlp(coarse.grid, coarse.layout, w, lam)
    a_hat, b_hat = coarse.geometry.constants_from_multipliers(coarse, raw)
    L, rs = coarse.problem.length, coarse.scale.stiffness
    s = np.linspace(0.0, L, samples)
    X = raw.states(s / L, derivatives=0)[0]
    tangent = X[3:6].T / np.linalg.norm(X[3:6].T, axis=1, keepdims=True)
    path.write_text(json.dumps({"dimension": 3, "s": s.tolist(), "position": (X[0:3].T * L).tolist(),
                                "tangent": tangent.tolist(), "curvature": np.zeros((samples, 2)).tolist(),
                                "multipliers": {"a": (a_hat * rs / L ** 2).tolist(), "b": (b_hat * rs / L).tolist()}}))


def _minimize_point(st, mn):
    """A stationary Solver's curve as the minimize NLP's variables on the same mesh: closed curves turned about e₁
    into the minimize gauge (centroid in the e₁e₂ plane; of the two such turns the smaller), the parallel
    normal turned about T back to U(0) = e₂; the controls from the Euler–Lagrange Darboux vector."""
    raw, g = st.warm_trajectory, st.geometry
    a_hat, b_hat = g.constants(st, raw)
    omega = g._omega(st, raw, a_hat, b_hat).T
    points = raw.collocation_states()
    framed = raw.X.shape[0] == 9
    phi = 0.0
    if st.problem.closed:
        weights = (st.grid.h[:, None] * st.scheme.B[None, :]).ravel()
        phi = math.atan2(-(points[2] @ weights), points[1] @ weights)
        phi = min((phi, phi + math.pi), key=lambda t: abs(t - round(t / (2 * math.pi)) * 2 * math.pi))
    c, s = math.cos(phi), math.sin(phi)
    R = np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])

    def turned(X):
        X = X.copy()
        for i in range(0, X.shape[0], 3):
            X[i:i + 3] = R @ X[i:i + 3]
        if framed:  # U(0) = R e₂ back to e₂: the constant turn −φ about T keeps the frame parallel
            X[6:9] = c * X[6:9] - s * np.cross(X[3:6].T, X[6:9].T).T
        return X

    points, omega = turned(points), R @ omega
    controls = (np.vstack([-np.sum(omega * np.cross(points[3:6].T, points[6:9].T).T, axis=0),
                           np.sum(omega * points[6:9], axis=0)]) if framed else omega)
    return mn.layout.join_w(turned(raw.X), turned(raw.xe[:, None])[:, 0], controls, np.zeros(0))


def _minimize_polish(problem, st):
    """The minimize answer on ``st``'s mesh from its stationary curve: Newton on the minimize NLP's KKT system
    (least-squares multipliers; its inertia check certifies a strict local minimiser), else (a family's zero
    eigenvalue) Ipopt from the same point. (label with the steps, steps, energy, converged)."""
    from ocp_elastica import stability
    from ocp_elastica.kkt import KKTNewton
    from ocp_elastica.status import ipopt_tolerance

    mn = oe.Solver(problem.replace(solver__refine=False, solver__stability=False), mesh=st.mesh)
    nlp, layout, derivatives = mn._own_nlp
    w0 = _minimize_point(st, mn)
    p = np.concatenate([mn.rho_points, mn.model.boundary_params])
    point = stability.kkt_point(stability.energy_gradient(nlp), layout, derivatives, w0, p, mn.model, mn.scheme,
                                mn.mesh, mn.scale, mn.problem, mn.geometry)
    run = KKTNewton(nlp, derivatives, layout, mn.model.n_branch).solve(
        w0, np.concatenate([point.lam, np.zeros(mn.model.n_branch)]), p, ipopt_tolerance(problem.solver["tol"]))
    if run.converged:
        return (f"KKT {run.iterations - run.chord_steps} + {run.chord_steps}", run.iterations,
                float(mn.energy_function(run.w, p)) * mn.scale.energy, True)
    mn._start_w = w0
    sol = mn.solve()
    return (f"Ipopt {sol.solver['iterations']} (KKT: {run.reason[:40]})", sol.solver["iterations"], sol.energy,
            sol.status == "solved")


def _polished(problem, coarse, iterate, energy, path, polish_minimum=False):
    """The stationary polish from one descent iterate: (Newton full steps, chord steps, converged, status,
    energy, stability index, accepted, the minimize polish (:func:`_minimize_polish`) or None). The minimize polish
    runs when accepted, or with ``polish_minimum`` for any certified curve of index 0."""
    from ocp_elastica import stability

    _iterate_file(coarse, iterate[0], iterate[2], path)
    st = oe.Solver(problem.replace(solver__mode="stationary", initial__shape="file", initial__path=str(path),
                                   solver__refine=False, solver__stability=False, solver__max_iter=1))
    sol = st.solve()
    run = st.polish
    converged = run is not None and run.converged
    index = stability.report(st)["index"] if converged else None
    accepted = converged and index == 0 and sol.energy <= energy
    return (run.iterations - run.chord_steps, run.chord_steps, converged, sol.status, sol.energy, index, accepted,
            _minimize_polish(problem, st) if accepted or (polish_minimum and sol.status == "solved" and index == 0)
            else None)


@pytest.mark.benchmark
def test_stationary_polish_benchmark(tmp_path, monkeypatch, capsys):
    """Issue 10's stationary polish once the minimiser's basin is reached, measured: every iterate of the coarse
    descent's Ipopt recorded; from iterate k its curve (collocation polynomials) and constants (continuity
    multipliers) go as a solution file to the problem in stationary mode ([initial] shape = "file", Newton on the
    problem's own mesh); accepted when Newton converges, the stability index is 0 and the energy is ≤ the
    iterate's; then Newton on the minimize NLP's KKT system (inertia-checked) gives the minimize answer. Prints the
    paper example's table k → (Newton steps, landed curve, index) and, for every descending file, the first
    accepted k and the count k + Newton + polish against the descent's (+ 4 or so on the problem's mesh)."""
    import json

    golden = json.loads(open("tests/golden.json").read())
    recorder = _Iterates()
    recorder.patch(monkeypatch)
    lines = []
    for name in DESCENDING:
        problem = load(name)
        B = golden[name]["energy"]
        recorder.seen.clear()
        coarse, csol = descent.basin(problem)
        seen = list(recorder.seen)
        energies = [f * coarse.scale.energy for _, f, _, _ in seen]
        n_eq = len(seen[0][3]) - coarse.model.n_branch
        within = {frac: next((k for k, e in enumerate(energies) if e <= (1 + frac) * B), None) for frac in (.5, .2, .05)}
        lines.append(f"\n`{name}`: descent {csol.solver['iterations']} Ipopt iterations; energy first within 50 %, "
                     f"20 %, 5 % of B = {B:.10f} at iterations {within[.5]}, {within[.2]}, {within[.05]}")
        paper = name == "paper_3d_right_minimize"
        ks = ([10, 20, 30, 40, 50, 52, 56, 58, 60, 63, 66, 68, 70, 74, 78, 82, 86, 89, 90, 94] if paper
              else range(len(seen)))
        if paper:
            lines += ["| k | energy of iterate k | max defect | Newton full + chord | stationary B | status | index | "
                      "accepted | minimize polish (full + chord) | minimize B | golden |", "| --- " * 11 + "|"]
        first = certified = None
        schedule, attempts, scheduled = (20, 30, 40, 50, 58, 66, 74, 82, 90), 0, False  # the issue's, then every 8
        for k in ks:
            row = _polished(problem, coarse, seen[k], energies[k], tmp_path / f"{name}_{k}.json", certified is None)
            full, chord, converged, status, energy, index, accepted, polish = row
            same = polish is not None and polish[3] and abs(polish[2] - B) <= 1e-11 * B
            if certified is None and polish is not None and status == "solved":
                certified = (k, full, chord, polish[0], polish[1], same)
            if paper and k in schedule and not scheduled:
                attempts += full + chord
            if accepted:
                assert same, (name, k, polish)  # an accepted polish lands on the golden minimiser
                if paper and k in schedule and not scheduled:
                    scheduled = True
                    lines.append(f"(checkpoints {schedule[:schedule.index(k) + 1]}: {k} Ipopt + {attempts} Newton "
                                 f"steps of all attempts + {polish[0]} = {k + attempts + polish[1]} in all)")
            if paper:
                polish_cells = f"{polish[0]} | {polish[2]:.10f} | {same}" if polish is not None else "– | – | –"

                lines.append(f"| {k} | {energies[k]:.4f} | {np.abs(seen[k][3][:n_eq]).max():.1e} | {full} + {chord} | "
                             f"{energy if converged else float('nan'):.10f} | {status} | {index} | {accepted} | {polish_cells} |")
            if accepted and first is None:
                first = (k, full, chord, polish[0], polish[1])
                if not paper and certified is not None:
                    break
        if first is not None:
            k, full, chord, label, steps = first
            lines.append(f"first accepted k = {k}: {k} Ipopt + {full} + {chord} Newton (full + chord) + {label} "
                         f"= {k + full + chord + steps} in all")
        if certified is not None:
            k, full, chord, label, steps, same = certified
            lines.append(f"first certified curve of index 0 (whatever its energy): k = {k}, {k} + {full} + {chord} + "
                         f"{label} = {k + full + chord + steps} in all, golden minimiser: {same}")
    with capsys.disabled():
        print("\n".join(lines))
