"""Speed of the Bayesian fit on a study shaped like paper 000 (6 subjects x 11 jumps).

Goal (issue 5): NUTS 4 chains x (1000 warm-up + 1000 draws) under 20 s on 2 cores,
compilation included, zero divergences, R-hat <= 1.01; MAP under 1 s.

Baseline in the same process: the classic least-squares analysis of the same
trajectories, so the ratio is comparable across machines.

    python benchmarks/bench_fit.py

The bench gives XLA 4 CPU devices (unless ``XLA_FLAGS`` names a count) so that
``--chain-method parallel`` has a device per chain to compare against; the default
"cores" method uses as many of them as there are cores either way.
"""

from __future__ import annotations

import os

if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (
        os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4"
    ).strip()

import argparse
import json
import resource
import time

import jax
import numpy as np


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--subjects", type=int, default=6)
    ap.add_argument("--jumps", type=int, default=11)
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--chains", type=int, default=4)
    ap.add_argument("--model", default="hierarchical")
    ap.add_argument("--chain-method", default="auto")
    ap.add_argument("--target-accept", type=float, default=None, help="NUTS's (default: ours)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--no-map", action="store_true", help="skip the two MAP fits")
    ap.add_argument("--no-nuts", action="store_true", help="skip the NUTS fit")
    ap.add_argument(
        "--bfgs",
        action="store_true",
        help="only time the MAP's BFGS from Python against optimistix's compiled loop",
    )
    ap.add_argument(
        "--calls",
        action="store_true",
        help="only time one gradient: standalone (with and without the host copies) and "
        "inside a compiled loop, interleaved; and the Python BFGS's own arithmetic per step",
    )
    ap.add_argument(
        "--start",
        action="store_true",
        help="only time NUTS's start (MAP, scatter terms' marginal mode), twice in this process",
    )
    ap.add_argument(
        "--map-seeds",
        default="",
        help="also time the MAP (second call) on the studies of these seeds, e.g. 0,1,2,3,4,5",
    )
    args = ap.parse_args(argv)

    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.study import fit_study, prepare_study
    from bayesjump.classic import analyze_trajectory
    from bayesjump.simulate import Perturbations, Spread, StudyConfig, simulate_study

    cfg = StudyConfig(
        n_subjects=args.subjects,
        n_jumps=args.jumps,
        perturbations=Perturbations(noise="fractal", noise_px=2.0, size_noise_px=0.3),
        spread=Spread(drift_subject_sd_m=0.05, drift_jump_sd_m=0.05, distance_sd_m=0.2),
    )

    def study(seed: int) -> list:
        sims = simulate_study(cfg, rng=np.random.default_rng(seed))
        return [(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims]

    items = study(args.seed)
    t0 = time.perf_counter()
    for _, _, traj, g in items:
        analyze_trajectory(traj, g=g)
    classic_s = time.perf_counter() - t0
    prep = prepare_study(items)
    spec = load_model_spec(args.model)
    out = {
        "jumps": prep.data.n_jumps,
        "frames_padded": int(prep.data.y_px.shape[1]),
        "devices": jax.local_device_count(),
        "classic_s": classic_s,
    }
    if args.start:
        from bayesjump.bayes import BayesModel
        from bayesjump.bayes._nuts_start import nuts_start

        model = BayesModel(spec, for_sampling=True)
        out["nuts_start_s"] = []
        for _ in range(2):  # the first call traces and compiles (or loads from the cache)
            t0 = time.perf_counter()
            nuts_start(model, prep.data, InferenceConfig(), key=jax.random.key(2))
            out["nuts_start_s"].append(time.perf_counter() - t0)
        print(json.dumps(out, indent=1))
        return out
    if args.calls:
        out.update(_gradient_calls(prep.data, spec))
        out["load_average_1min"] = os.getloadavg()[0]
        print(json.dumps(out, indent=1))
        return out
    if args.bfgs:
        out.update(_bfgs_against_optimistix(prep.data, spec))
        print(json.dumps(out, indent=1))
        return out
    out["gradient_ms"] = _gradient_ms(prep.data, spec)
    out.update(_leapfrog_ms(prep.data, spec))
    out["sampler_over_model_sites"] = out["sampler_step_ms"] / out["model_sites_step_ms"]
    target_accept = (
        InferenceConfig().target_accept if args.target_accept is None else args.target_accept
    )
    out["dimension"], out["ideal_leapfrog_steps"] = _ideal_steps(
        prep.data, spec, target_accept=target_accept, seed=args.seed
    )
    for label in () if args.no_map else ("map_first", "map_second"):
        t0 = time.perf_counter()
        r = fit_study(prep, spec, method="map", key=jax.random.key(1))
        out[label + "_s"] = time.perf_counter() - t0
        out["map_steps"] = r.extra["mode_steps"]
    if args.map_seeds:  # the same compiled functions: every study has the same shape
        per = {}
        for seed in (int(x) for x in args.map_seeds.split(",")):
            p = prepare_study(study(seed))
            fit_study(p, spec, method="map", key=jax.random.key(1))  # first call: compile
            t0 = time.perf_counter()
            r = fit_study(p, spec, method="map", key=jax.random.key(1))
            per[seed] = {
                "s": round(time.perf_counter() - t0, 3),
                "steps": r.extra["mode_steps"],
                "status": r.status,
            }
        out["map_by_seed"] = per
        out["map_median_s"] = float(np.median([v["s"] for v in per.values()]))
        out["map_max_s"] = max(v["s"] for v in per.values())
    if args.no_nuts:
        print(json.dumps(out, indent=1))
        return out
    icfg = InferenceConfig(
        num_warmup=args.draws,
        num_samples=args.draws,
        num_chains=args.chains,
        chain_method=args.chain_method,
        target_accept=target_accept,
    )
    t0 = time.perf_counter()
    r = fit_study(prep, spec, method="nuts", key=jax.random.key(2), config=icfg)
    out["nuts_s"] = time.perf_counter() - t0
    d = r.diagnostics
    out.update(
        chain_method=r.extra["chain_method"],
        start_s=r.extra["start_s"],
        sampling_s=r.extra["sampling_s"],
        output_s=r.extra["output_s"],
        mean_leapfrog_steps=r.extra["mean_leapfrog_steps"],
        divergences=d.n_divergent,
        max_rhat=d.max_rhat,
        min_ess_bulk=d.min_ess_bulk,
        min_ess_tail=d.min_ess_tail,
        nuts_over_classic=out["nuts_s"] / max(classic_s, 1e-9),
        max_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    )
    print(json.dumps(out, indent=1))
    return out


def _gradient_ms(data, spec, n: int = 500) -> float:
    """One gradient of the sampler's log density, timed inside a compiled loop (as NUTS
    runs it: no dispatch overhead)."""
    from bayesjump.bayes import BayesModel
    from bayesjump.bayes._potential import unconstrained_init

    z0, pot, _ = unconstrained_init(BayesModel(spec, for_sampling=True), data, jax.random.key(0))
    g = jax.grad(pot)

    @jax.jit
    def loop(z, d):
        def body(i, z):
            return jax.tree_util.tree_map(lambda a, b: a - 1e-12 * b, z, g(z, d))

        return jax.lax.fori_loop(0, n, body, z)

    jax.block_until_ready(loop(z0, data))
    t0 = time.perf_counter()
    jax.block_until_ready(loop(z0, data))
    return (time.perf_counter() - t0) / n * 1e3


def _gradient_calls(data, spec, n: int = 200, rounds: int = 5) -> dict:
    """Milliseconds per gradient of the MAP's compiled ``value_and_grad`` (padded study),
    median over ``rounds`` interleaved rounds of ``n`` calls: called from Python as the
    BFGS calls it (NumPy in, the value and the gradient copied out), with the input on
    the device and the result only waited for, a function of as many arguments that does
    nothing, and ``n`` gradients inside one compiled loop (also with the study's arrays
    made to depend on the loop's carry, so that XLA can hoist none of the work that
    depends on the data alone out of the loop); and the BFGS's own NumPy
    arithmetic per step (a quadratic of the same dimension)."""
    import jax.numpy as jnp

    from bayesjump.bayes import BayesModel, InferenceConfig
    from bayesjump.bayes._potential import bfgs, potential_functions
    from bayesjump.bayes.data import pad_study

    d = jax.device_put(pad_study(data))
    flat0, fns = potential_functions(BayesModel(spec, for_sampling=True), d, InferenceConfig())
    x = np.asarray(flat0)
    xd = jnp.asarray(x)
    vg = fns.value_and_grad
    grad = jax.grad(fns.potential)
    nothing = jax.jit(lambda z, dd: z[0] + dd.y_px[0, 0])

    @jax.jit
    def loop(z, dd):
        return jax.lax.fori_loop(0, n, lambda i, z: z - 1e-12 * grad(z, dd), z)

    def tie(dd, z):  # every float array of the study depends on the carry: nothing hoisted
        e = 0.0 * z[0]
        return jax.tree_util.tree_map(
            lambda a: a + e if jnp.issubdtype(a.dtype, jnp.floating) else a, dd
        )

    @jax.jit
    def loop_tied(z, dd):
        return jax.lax.fori_loop(0, n, lambda i, z: z - 1e-12 * grad(z, tie(dd, z)), z)

    def as_bfgs():
        f, g = vg(x, d)
        return float(f), np.asarray(g)

    calls = {
        "from_python_ms": as_bfgs,
        "device_input_ms": lambda: jax.block_until_ready(vg(xd, d)),
        "empty_function_ms": lambda: jax.block_until_ready(nothing(xd, d)),
    }
    loops = {"in_compiled_loop_ms": loop, "in_loop_data_tied_ms": loop_tied}
    times: dict[str, list] = {k: [] for k in [*calls, *loops]}
    for f in loops.values():
        jax.block_until_ready(f(xd, d))
    for _ in range(rounds):
        for k, f in calls.items():
            f()
            t0 = time.perf_counter()
            for _ in range(n):
                f()
            times[k].append((time.perf_counter() - t0) / n * 1e3)
        for k, f in loops.items():
            t0 = time.perf_counter()
            jax.block_until_ready(f(xd, d))
            times[k].append((time.perf_counter() - t0) / n * 1e3)
    out = {k: round(float(np.median(v)), 3) for k, v in times.items()}
    a = np.linspace(1.0, 100.0, x.size)

    def quad(y):
        return float(0.5 * y @ (a * y) - y.sum()), a * y - 1.0

    t0 = time.perf_counter()
    sol = bfgs(quad, np.zeros(x.size), rtol=1e-7, atol=1e-7, max_steps=300)
    out["bfgs_arithmetic_ms_per_step"] = round((time.perf_counter() - t0) / sol.steps * 1e3, 3)
    out["dimension"] = int(x.size)
    return out


def _bfgs_against_optimistix(data, spec, reps: int = 3) -> dict:
    """The MAP's BFGS (Python, around the compiled potential) against the same
    algorithm compiled as one optimistix loop around the gradient (what run_map did
    before), from the same scaled start, interleaved in this process; plus one
    structured Hessian (central differences of the gradient)."""
    import jax.numpy as jnp
    import optimistix as optx

    from bayesjump.bayes import BayesModel, InferenceConfig
    from bayesjump.bayes._potential import potential_functions

    cfg = InferenceConfig()
    data = jax.device_put(data)
    flat0, fns = potential_functions(BayesModel(spec, for_sampling=True), data, cfg)
    x0 = np.asarray(flat0)
    h0 = np.abs(np.diag(fns.hess(x0, data)))
    scale = 1.0 / np.sqrt(np.where(np.isfinite(h0) & (h0 > 1e-8), h0, 1.0))

    @jax.jit
    def solve(x0, scale, d):
        return optx.minimise(
            lambda y, dd: fns.potential(x0 + scale * y, dd),
            optx.BFGS(rtol=cfg.map_rtol, atol=cfg.map_rtol),
            jnp.zeros_like(x0),
            args=d,
            max_steps=cfg.map_max_steps,
            throw=False,
        )

    t0 = time.perf_counter()
    jax.block_until_ready(solve(x0, scale, data).value)
    out = {
        "optimistix_compile_s": time.perf_counter() - t0,
        "bfgs_python_s": [],
        "bfgs_optimistix_s": [],
    }
    for _ in range(reps):
        t0 = time.perf_counter()
        sol = solve(x0, scale, data)
        jax.block_until_ready(sol.value)
        out["bfgs_optimistix_s"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        mine = fns.solve(x0, scale, data)
        out["bfgs_python_s"].append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    fns.hess(x0 + scale * mine.value, data, scale)
    out["hessian_s"] = time.perf_counter() - t0
    out["steps_python"], out["steps_optimistix"] = mine.steps, int(sol.stats["num_steps"])
    return out


def _ideal_steps(data, spec, *, target_accept: float, seed: int) -> tuple[int, float]:
    """Leapfrog steps per iteration NUTS takes on a standard normal of the sampler's
    dimension (same target_accept, 1 chain x (1000 + 1000)): the floor a perfect metric
    would reach, against which the study's ``mean_leapfrog_steps`` is measured."""
    import numpyro
    import numpyro.distributions as dist
    from numpyro.infer import MCMC, NUTS

    from bayesjump.bayes import BayesModel, InferenceConfig
    from bayesjump.bayes._potential import potential_functions

    # the sampler's model, as _leapfrog_ms compiled it: served from potential_functions's cache
    model = BayesModel(spec, for_sampling=True)
    flat0, _ = potential_functions(model, data, InferenceConfig())
    dim = int(flat0.size)

    def normal():
        numpyro.sample("x", dist.Normal(0.0, 1.0).expand((dim,)).to_event(1))

    mcmc = MCMC(
        NUTS(normal, target_accept_prob=target_accept),
        num_warmup=1000,
        num_samples=1000,
        progress_bar=False,
    )
    mcmc.run(jax.random.key(seed), extra_fields=("num_steps",))
    return dim, float(np.mean(np.asarray(mcmc.get_extra_fields()["num_steps"])))


def _leapfrog_ms(data, spec, n: int = 60) -> dict:
    """One leapfrog step of NUTS (fixed step size, full trees of 63 steps, after
    compilation): run_nuts's sampler of one flat vector, and NumPyro's NUTS on the
    model's sites (what run_nuts did before), from the same start in the same process."""
    from numpyro.infer import MCMC, NUTS

    from bayesjump.bayes import BayesModel, InferenceConfig
    from bayesjump.bayes._potential import flat_model, potential_functions

    model = BayesModel(spec, for_sampling=True)
    flat0, fns = potential_functions(model, data, InferenceConfig())
    z0 = fns.unravel(flat0)
    kw = dict(step_size=1e-3, adapt_step_size=False, adapt_mass_matrix=False, max_tree_depth=6)
    out = {}
    for name, m, init in (
        ("sampler_step_ms", flat_model(fns.potential, flat0.size), {"x": flat0}),
        ("model_sites_step_ms", model, z0),
    ):
        mcmc = MCMC(NUTS(m, **kw), num_warmup=0, num_samples=n, progress_bar=False)
        times = []
        for rep in range(2):  # the first call compiles
            t0 = time.perf_counter()
            mcmc.run(jax.random.key(rep), data, init_params=init, extra_fields=("num_steps",))
            steps = np.asarray(mcmc.get_extra_fields()["num_steps"]).sum()
            times.append((time.perf_counter() - t0) / steps * 1e3)
        out[name] = times[-1]
    return out


if __name__ == "__main__":
    main()
