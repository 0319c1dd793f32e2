#!/usr/bin/env python3
"""GrainLearning 2.0.5 (iterative Bayesian filter, Cheng et al. 2023) on a cemdem stage-1
campaign, with cemdem as its simulator: the campaign's free parameters and bounds, its lab
curves, `specimens` calibration packings per point and cemdem's stage-1 misfit (the RMS
difference of the model's and the lab's mean curve on a 40-point strain grid up to the
median last lab strain, divided by the lab peak). Counts the DEM runs (one packing each)
until a sample first reaches the target misfit.

    python3 -m venv VENV && VENV/bin/pip install grainlearning==2.0.5
    VENV/bin/python benches/gl_stage1.py calibrations/twin_real_monotonic.toml \
        [--seed 0] [--samples 20] [--iters 10] [--target 0.05] [--jobs 2] [--out result.json]

Each point is one `cemdem twin <scene> --seeds 11,12,... --set <parameters>` (the run a
calibration point makes with `stress_scale = "off"`: every parameter through the DEM, at its
own stiffness). GrainLearning samples the bounds linearly, as its examples and the peer
script in ../shared/peers do; with --log it samples the logarithm of every parameter the
campaign searches on a log scale, as cemdem's design does. A point that the material refuses (for example C0 ≤ σt0·tan φ)
makes no DEM run, costs nothing and gets a zero curve, as in the peer script. The search
stops after the iteration in which the target is first reached (later iterations cannot
change the count), or after --iters iterations. The result is one JSON line on stdout
(and in --out): DEM runs to the target (null if never), all DEM runs, the best misfit and
its parameters.

Written for cemdem's benchmarks: GrainLearning is not a dependency of cemdem.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from grainlearning import BayesianCalibration, IODynamicSystem


class TargetReached(Exception):
    """Raised from the callback to end the search once the count is known."""


def read_curve(path):
    with open(path) as f:
        rows = [line for line in f if not line.startswith("#")]
    r = list(csv.DictReader(rows))
    return (np.array([float(x["flexural_strain"]) for x in r]),
            np.array([float(x["flexural_stress_mpa"]) for x in r]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("campaign")
    ap.add_argument("--seed", type=int, default=0, help="GrainLearning's sampler seed")
    ap.add_argument("--samples", type=int, default=20, help="samples per iteration")
    ap.add_argument("--iters", type=int, default=10, help="at most this many iterations")
    ap.add_argument("--target", type=float, default=0.05)
    ap.add_argument("--jobs", type=int, default=2, help="points run at a time")
    ap.add_argument("--bin", default=None, help="cemdem binary (default target/release/cemdem)")
    ap.add_argument("--packing-seeds", default=None,
                    help="calibration packings (default 11, 12, ... one per `specimens`)")
    ap.add_argument("--out", default=None, help="also write the result line here")
    ap.add_argument("--log", action="store_true",
                    help="sample ln(value) of the campaign's log-scale parameters")
    a = ap.parse_args()

    root = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
    binary = os.path.abspath(a.bin or os.path.join(root, "target/release/cemdem"))
    campaign_path = os.path.abspath(a.campaign)
    out_path = os.path.abspath(a.out) if a.out else None
    base = os.path.dirname(campaign_path)
    with open(campaign_path, "rb") as f:
        camp = tomllib.load(f)
    mono = camp["monotonic"]
    scene = os.path.normpath(os.path.join(base, mono["scene"]))
    curves = [os.path.normpath(os.path.join(base, c)) for c in mono["curves"]]
    n_spec = int(mono.get("specimens", 3))
    seeds = a.packing_seeds or ",".join(str(11 + i) for i in range(n_spec))
    params = mono["parameters"]
    for p in params:
        if "lower" not in p or "upper" not in p:
            sys.exit(f"{campaign_path}: parameter {p['name']} needs lower and upper for this benchmark")
    names = [p["name"] for p in params]
    logs = [a.log and p.get("scale") == "log" for p in params]
    # GrainLearning's coordinates: the value, or its logarithm (--log).
    to_gl = lambda v, lg: math.log(v) if lg else v
    from_gl = lambda x, lg: math.exp(x) if lg else x
    lower = [to_gl(float(p["lower"]), lg) for p, lg in zip(params, logs)]
    upper = [to_gl(float(p["upper"]), lg) for p, lg in zip(params, logs)]
    truth = {p["name"]: p.get("truth") for p in params}

    labs = [read_curve(c) for c in curves]
    emax = float(np.median([e[-1] for e, _ in labs]))
    grid = np.linspace(emax / 40, emax, 40)
    lab = np.mean([np.interp(grid, e, s, right=s[-1]) for e, s in labs], axis=0)
    peak = float(lab.max())

    work = tempfile.mkdtemp(prefix="gl_cemdem_")
    os.chdir(work)
    with open("obs_data.txt", "w") as f:
        f.write("# e S\n")
        for x, y in zip(grid, lab):
            f.write("%.10e %.10e\n" % (x, y))

    state = {"runs": 0, "first_hit": None, "best": (math.inf, None), "points": 0, "refused": 0}

    def evaluate(values):
        """One point: the mean model curve on the grid, or None if the material refuses it."""
        sets = []
        for p, x, lg in zip(params, values, logs):
            v = from_gl(x, lg)
            for field in [p["name"]] + list(p.get("also", [])):
                sets.append(f"{field}={v:.10g}")
        out = tempfile.mkdtemp(prefix="pt_", dir=work)
        r = subprocess.run([binary, "twin", scene, "--seeds", seeds, "--set", ",".join(sets),
                            "--out", out, "--threads", "1"], cwd=root, capture_output=True, text=True)
        if r.returncode != 0:
            return None
        ys = []
        for s in seeds.split(","):
            e, st = read_curve(f"{out}/beam_{s}.csv")
            ys.append(np.interp(grid, e, st, right=st[-1]))
        return np.mean(ys, axis=0)

    def callback(calib):
        s = calib.system
        it = s.curr_iter
        mag = math.floor(math.log(s.num_samples, 10)) + 1
        samples = [list(map(float, row)) for row in s.param_data]
        with ThreadPoolExecutor(max_workers=a.jobs) as pool:
            results = list(pool.map(evaluate, samples))
        # Counted in sample order, so that the count does not depend on --jobs.
        for j, (values, y) in enumerate(zip(samples, results)):
            state["points"] += 1
            if y is None:
                state["refused"] += 1
                y = np.zeros_like(grid)
            else:
                state["runs"] += n_spec
                m = float(np.sqrt(np.mean((y - lab) ** 2)) / peak)
                if m < state["best"][0]:
                    state["best"] = (m, {n: from_gl(x, lg) for n, x, lg in zip(names, values, logs)})
                if state["first_hit"] is None and m <= a.target:
                    state["first_hit"] = state["runs"]
            desc = f"{s.sim_name}_Iter{it}_Sample{str(j).zfill(mag)}"
            with open(desc + "_sim.txt", "w") as f:
                f.write("# e S\n")
                for x, v in zip(grid, y):
                    f.write("%.10e %.10e\n" % (x, v))
            with open(desc + "_param.txt", "w") as f:
                f.write("# " + " ".join(names) + "\n")
                f.write(" ".join("%.10e" % v for v in values) + "\n")
        print(f"iteration {it}: {state['runs']} DEM runs, best misfit {state['best'][0]:.4f}",
              file=sys.stderr, flush=True)
        if state["first_hit"] is not None:
            raise TargetReached

    calib = BayesianCalibration.from_dict({
        "num_iter": a.iters, "error_tol": 1e-9, "callback": callback, "save_fig": -1, "threads": 1,
        "system": {"system_type": IODynamicSystem, "param_names": names,
                   "param_min": lower, "param_max": upper, "num_samples": a.samples,
                   "obs_data_file": "obs_data.txt", "obs_names": ["S"], "ctrl_name": "e",
                   "sim_name": "cem", "sim_data_dir": os.path.join(work, "sim_data"),
                   "sim_data_file_ext": ".txt"},
        "inference": {"Bayes_filter": {"ess_target": 0.3},
                      "sampling": {"max_num_components": 1, "random_state": a.seed}},
    })
    t0 = time.perf_counter()
    stopped = "iterations"
    try:
        calib.run()
    except TargetReached:
        stopped = "target"
    except Exception as e:  # GrainLearning's own stop (for example a degenerate posterior)
        stopped = "grainlearning: " + repr(e)[:160]
    result = {"campaign": os.path.relpath(campaign_path, root), "seed": a.seed,
              "log_sampling": a.log,
              "samples": a.samples, "packings_per_point": n_spec,
              "dem_runs_to_target": state["first_hit"], "dem_runs": state["runs"],
              "points": state["points"], "refused_points": state["refused"],
              "best_misfit": state["best"][0], "best_point": state["best"][1], "truth": truth,
              "stopped_by": stopped, "wall_s": round(time.perf_counter() - t0, 1)}
    line = json.dumps(result)
    print(line)
    if out_path:
        with open(out_path, "w") as f:
            f.write(line + "\n")


if __name__ == "__main__":
    main()
