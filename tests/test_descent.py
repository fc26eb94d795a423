"""The coarse descent of a cold 3-D minimize solve (ocp_elastica/descent.py): it lands on the minimiser that
the direct solve on the problem's mesh reaches from the same guess (the independent truth here: the same NLP
solved by Ipopt from the guess, no descent), the problem's mesh then only polishes, its cost is in the
reported timings, and it is skipped or harmless where it does not apply."""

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
    assert sol.stability["eigenvalues"][0] > 0.1  # well away from a degenerate minimum (0.92 measured)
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
