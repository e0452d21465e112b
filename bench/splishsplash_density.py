#!/usr/bin/env python3
"""SPlisHSPlasH's measured density error, for the comparison with ours (docs/performance.md).

Runs the peer runner (`../shared/peers/splishsplash_run.py`, unchanged, with the arguments
given after its path) with its time-step callback wrapped: after each step it reads every
fluid particle's density, which SPlisHSPlasH's DFSPH computed by summation (fluid and
volume-map boundary) at the positions the step started from, that is, where the step
before moved them. It prints the mean over the fluid of max(rho/rho0 - 1, 0), averaged over
the steps and at its largest: the quantity `sph bench` reports as ours. SPlisHSPlasH itself
reports only its solve's own prediction. The reads run in Python between steps, so this run
is not timed: the timed run is the runner's own.

Usage: python splishsplash_density.py PATH/TO/splishsplash_run.py --method DFSPH --stop 1.0
(with the venv and LD_PRELOAD of ../shared/peers/splishsplash_dambreak.sh).
"""
import os
import runpy
import sys

import numpy as np
import pysplishsplash as sph

runner = sys.argv[1]
sys.argv = [runner] + sys.argv[2:]
# the whole run, and from t = 0.1 s on (past SPlisHSPlasH's start, when its first steps
# push the fluid off the boundary's volume map: see docs/performance.md)
LATE = 0.1
stats = {"steps": 0, "sum": 0.0, "max": 0.0, "late_steps": 0, "late_sum": 0.0, "late_max": 0.0}
set_callback = sph.Exec.SimulatorBase.setTimeStepCB


def with_density_probe(self, callback):
    def probed():
        callback()
        fluid = sph.Simulation.getCurrent().getFluidModel(0)
        rho0 = fluid.getDensity0()
        rho = np.fromiter((fluid.getDensity(i) for i in range(fluid.numActiveParticles())), dtype=float)
        error = float(np.maximum(rho / rho0 - 1.0, 0.0).mean())
        stats["steps"] += 1
        stats["sum"] += error
        stats["max"] = max(stats["max"], error)
        if sph.TimeManager.getCurrent().getTime() >= LATE:
            stats["late_steps"] += 1
            stats["late_sum"] += error
            stats["late_max"] = max(stats["late_max"], error)
        if os.environ.get("PROBE_LOG"):
            print(f"probe: step {stats['steps']} mean compression {error:.3e}", flush=True)

    return set_callback(self, probed)


sph.Exec.SimulatorBase.setTimeStepCB = with_density_probe
try:
    runpy.run_path(runner, run_name="__main__")
finally:
    n, late = max(stats["steps"], 1), max(stats["late_steps"], 1)
    print(f"measured_density_error: steps {stats['steps']} mean {stats['sum'] / n:.3e} max {stats['max']:.3e}")
    print(
        f"measured_density_error from t = {LATE} s: steps {stats['late_steps']} "
        f"mean {stats['late_sum'] / late:.3e} max {stats['late_max']:.3e}"
    )
