#!/usr/bin/env python3
"""Couples the plant FMU and the controller FMU in a loop with FMPy (FMI 3.0 co-simulation).

The master calls the two FMUs in the order of `hil run --clock lockstep` (docs/FMI.md): at each
communication point t the plant's outputs (the sensor sample taken at t) go to the controller,
the controller steps from t (its command of t), the command goes to the plant, and the plant
steps from t to t + h under it. With h = 0.1 s (the controller's period) this is the run of
`hil run` with the same scenario and seed.

    python3 tools/fmi/couple.py --plant target/fmu/dp_plant.fmu \
        --controller target/fmu/dp_controller.fmu --duration 600 --out coupled.csv

writes t_s and the plant's true position and heading at every communication point, every float
written in full (Python's repr: the shortest text that reads back as the same double).
"""

import argparse
import shutil
import sys
import time

from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

# The plant's outputs the controller takes, and the controller's outputs the plant takes: the
# fields of the protocol's sensor sample, thruster feedback and actuator command.
SENSOR = [
    "sensor_fresh", "sensor_seq", "north_m", "east_m", "down_m", "roll_rad", "pitch_rad",
    "heading_rad", "u_mps", "v_mps", "w_mps", "yaw_rate_radps", "wind_speed_mps",
    "wind_from_rad", "sensor_valid", "feedback_fresh", "feedback_seq", "fb_thrust_n",
    "fb_azimuth_rad", "fb_status",
]
COMMAND = ["tau_x_n", "tau_y_n", "tau_n_nm", "cmd_count", "cmd_thrust_n", "cmd_azimuth_rad",
           "cmd_status"]
RECORD = ["true_north_m", "true_east_m", "true_heading_rad"]


class Fmu:
    """One instance of an FMU, its variables by name."""

    def __init__(self, path, name, log=None):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.slave = FMU3Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(loggingOn=True, logMessage=log)
        # Errors (category logAll) are logged; the trace of every call is not.
        self.slave.setDebugLogging(False, ["trace"])

    def _var(self, name):
        v = self.vars[name]
        n = 1
        for d in v.dimensions:
            n *= int(d.start)
        return v, n

    def get(self, name):
        v, n = self._var(name)
        return getattr(self.slave, "get" + v.type)([v.valueReference], nValues=n)

    def set(self, name, values):
        v, _ = self._var(name)
        getattr(self.slave, "set" + v.type)([v.valueReference], values)

    def start(self, params):
        for k, x in params.items():
            self.set(k, [x])
        self.slave.enterInitializationMode(startTime=0.0)
        self.slave.exitInitializationMode()

    def close(self):
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def couple(plant_path, controller_path, duration_s, h_s, plant_params, controller_params,
           record=None, jacobi=False):
    """Runs the loop; calls record(t, plant) at every communication point, t = 0 included.
    With `jacobi` both FMUs step on the other's outputs of the previous point (a Jacobi master):
    the plant then gets the command of t - h over its step from t, which hil run never does."""
    plant = Fmu(plant_path, "plant")
    ctrl = Fmu(controller_path, "controller")
    plant.start(plant_params)
    ctrl.start(controller_params)
    steps = int(round(duration_s / h_s))
    t0 = time.perf_counter()
    for k in range(steps):
        # Integer step counts, so that every communication point is the time hil run ticks at.
        t = k * h_s
        if record:
            record(t, plant)
        if jacobi:
            command = [ctrl.get(name) for name in COMMAND]
        for name in SENSOR:
            ctrl.set(name, plant.get(name))
        ctrl.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h_s)
        for name, value in zip(COMMAND, command if jacobi else [ctrl.get(n) for n in COMMAND]):
            plant.set(name, value)
        plant.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h_s)
    wall = time.perf_counter() - t0
    if record:
        record(steps * h_s, plant)
    plant.close()
    ctrl.close()
    return wall


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plant", required=True)
    ap.add_argument("--controller", required=True)
    ap.add_argument("--duration", type=float, default=600.0, help="simulated time (s)")
    ap.add_argument("--step", type=float, default=0.1, help="communication step (s)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--actuation", type=int, default=0, help="0 tau on the hull, 1 thrusters")
    ap.add_argument("--out", help="CSV of t_s and the true position and heading")
    ap.add_argument("--jacobi", action="store_true",
                    help="a Jacobi master (not hil run's order): for comparison only")
    a = ap.parse_args()
    rows = []

    def record(t, plant):
        rows.append([t] + [plant.get(n)[0] for n in RECORD])

    wall = couple(a.plant, a.controller, a.duration, a.step,
                  {"seed": a.seed, "actuation": a.actuation}, {"actuation": a.actuation},
                  record if a.out else None, jacobi=a.jacobi)
    if a.out:
        with open(a.out, "w") as f:
            f.write("t_s," + ",".join(RECORD) + "\n")
            for r in rows:
                f.write(",".join(repr(x) for x in r) + "\n")
    print(f"coupled {a.duration} s at h = {a.step} s in {wall:.2f} s wall", file=sys.stderr)


if __name__ == "__main__":
    main()
