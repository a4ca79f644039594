#!/usr/bin/env python3
"""Throughput of the plant FMU under FMPy against `hil run` of the same scenario (docs/FMI.md).

    target/fmpy-venv/bin/python tools/fmi/bench.py --hil target/release/hil \
        --plant target/fmu/dp_plant.fmu --controller target/fmu/dp_controller.fmu

Three ways through the standby scenario, 600 s simulated at seed 1 (12 000 plant steps of
0.05 s), each timed REPEATS times over its stepping loop only (not the start-up that loads the
database):
  plant FMU     the plant alone, doStep(0.1 s) and a read of the sensor outputs per step
                (and, apart, doStep alone: the FMU's own cost without FMPy's per-call one);
  coupled FMUs  both FMUs in tools/fmi/couple.py's loop (every output copied every step);
  hil run       `hil run --preset standby --duration 600 --seed 1` (its loop's wall_time_s).
Prints plant steps per second (median, and the range over the repeats) and the ratios.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from couple import SENSOR, Fmu, couple  # noqa: E402

DURATION_S = 600.0
H_S = 0.1
PLANT_STEPS = int(round(DURATION_S / 0.05))


def plant_alone(path, read=True):
    f = Fmu(path, "bench")
    f.start({"seed": 1})
    t0 = time.perf_counter()
    for k in range(int(round(DURATION_S / H_S))):
        f.slave.doStep(currentCommunicationPoint=k * H_S, communicationStepSize=H_S)
        for name in SENSOR if read else []:
            f.get(name)
    wall = time.perf_counter() - t0
    f.close()
    return wall


def coupled(plant, ctrl):
    return couple(plant, ctrl, DURATION_S, H_S, {"seed": 1}, {})


def hil_run(hil):
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([hil, "run", "--preset", "standby", "--duration", str(DURATION_S),
                        "--seed", "1", "--no-plots", "--out", out],
                       check=True, stdout=subprocess.DEVNULL)
        with open(os.path.join(out, "summary.json")) as f:
            return json.load(f)["wall_time_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hil", required=True)
    ap.add_argument("--plant", required=True)
    ap.add_argument("--controller", required=True)
    ap.add_argument("--repeats", type=int, default=5)
    a = ap.parse_args()
    ways = {
        "plant FMU, doStep only": lambda: plant_alone(a.plant, read=False),
        "plant FMU (FMPy)": lambda: plant_alone(a.plant),
        "coupled FMUs (FMPy)": lambda: coupled(a.plant, a.controller),
        "hil run": lambda: hil_run(a.hil),
    }
    rates = {}
    for name, run in ways.items():
        r = [PLANT_STEPS / run() for _ in range(a.repeats)]
        rates[name] = statistics.median(r)
        print(f"{name:22s} {rates[name]:10.0f} plant steps/s "
              f"(range {min(r):.0f}-{max(r):.0f} over {a.repeats} runs)")
    h = rates["hil run"]
    print(f"plant FMU / hil run    {rates['plant FMU (FMPy)'] / h:.3f}")
    print(f"doStep only / hil run  {rates['plant FMU, doStep only'] / h:.3f}")
    print(f"coupled FMUs / hil run {rates['coupled FMUs (FMPy)'] / h:.3f}")


if __name__ == "__main__":
    main()
