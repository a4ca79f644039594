#!/usr/bin/env python3
"""The FMPy checks of the two FMUs (run by fmu/dp-fmu/tests/fmpy.rs; docs/FMI.md).

    checks.py validate FMU...          FMPy's own FMI 3.0 validation of each FMU
    checks.py two-instances PLANT      two plant instances in one process are independent
    checks.py bad-inputs PLANT CTRL    invalid parameters and inputs are errors naming the variable
    checks.py faults PLANT             the fault switches act on the outputs

Each prints what it found and exits non-zero when a check fails.
"""

import sys

from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from couple import Fmu  # noqa: E402


def validate(paths):
    bad = 0
    for p in paths:
        problems = validate_fmu(p)
        print(f"{p}: {len(problems)} problems")
        for q in problems:
            print(f"  {q}")
        bad += len(problems)
    return bad == 0


def plant_run(path, seed, steps, other=None):
    """The plant under zero command from t = 0 for `steps` steps of 0.1 s; with `other` (a
    second seed) a second instance is stepped in the same process, interleaved."""
    a = Fmu(path, f"plant-{seed}")
    a.start({"seed": seed})
    b = None
    if other is not None:
        b = Fmu(path, f"plant-{other}")
        b.start({"seed": other})
    rows = []
    for k in range(steps):
        for f in [a, b] if b else [a]:
            f.slave.doStep(currentCommunicationPoint=k * 0.1, communicationStepSize=0.1)
        rows.append((a.get("true_north_m")[0], a.get("true_heading_rad")[0],
                     b.get("true_north_m")[0] if b else None))
    a.close()
    if b:
        b.close()
    return rows


def two_instances(path):
    steps = 600
    together = plant_run(path, 1, steps, other=2)
    alone_1 = plant_run(path, 1, steps)
    alone_2 = plant_run(path, 2, steps)
    same_1 = all(t[0] == a[0] and t[1] == a[1] for t, a in zip(together, alone_1))
    same_2 = all(t[2] == a[0] for t, a in zip(together, alone_2))
    differ = any(a[0] != b[0] for a, b in zip(alone_1, alone_2))
    print(f"two instances, 60 s: seed 1 as alone {same_1}, seed 2 as alone {same_2}, "
          f"seeds differ {differ}")
    return same_1 and same_2 and differ


def bad_inputs(plant, ctrl):
    """Each case must raise an FMI error whose logged message names the variable, and the
    process must go on to the next."""
    ok = True

    def case(what, path, params, inputs, step, want):
        nonlocal ok
        log = []

        def logger(env, status, category, message):
            log.append(message.decode())

        f = Fmu(path, what, log=logger)
        raised = False
        try:
            f.start(params)
            for k, v in inputs.items():
                f.set(k, [v] * f._var(k)[1])
            f.slave.doStep(currentCommunicationPoint=0.0, communicationStepSize=step)
        except FMICallException:
            raised = True
        named = any(want in m for m in log)
        print(f"{what}: fmi3Error {raised}, message names {want!r} {named}: "
              f"{[m for m in log if want in m][:1]}")
        ok = ok and raised and named
        f.slave.freeInstance()

    nan = float("nan")
    case("negative hs_m", plant, {"hs_m": -1.0}, {}, 0.1, "hs_m")
    case("actuation 7", plant, {"actuation": 7}, {}, 0.1, "actuation")
    case("unreadable database", plant, {"database": "/nonexistent/db.json"}, {}, 0.1,
         "database")
    case("NaN tau_x_n", plant, {}, {"tau_x_n": nan}, 0.1, "tau_x_n")
    case("NaN cmd_thrust_n", plant, {"actuation": 1}, {"cmd_thrust_n": nan}, 0.1,
         "cmd_thrust_n[0]")
    case("step 0.07 s", plant, {}, {}, 0.07, "communicationStepSize")
    case("NaN setpoint_north_m", ctrl, {}, {"setpoint_north_m": nan}, 0.1, "setpoint_north_m")
    case("law 3", ctrl, {"law": 3}, {}, 0.1, "law")
    case("controller step 0.2 s", ctrl, {}, {}, 0.2, "communicationStepSize")
    return ok


def faults(path):
    """Each switch, turned on at t = 10 s of a run on the thrusters (a fixed command), shows in
    the outputs; before it the run is the run without it."""
    def run(switch, value):
        f = Fmu(path, "faults")
        f.start({"actuation": 1})
        f.set("cmd_thrust_n", [2e5] * 8)
        rows = []
        for k in range(200):
            if k == 100 and switch:
                f.set(switch, value)
            f.slave.doStep(currentCommunicationPoint=k * 0.1, communicationStepSize=0.1)
            rows.append({n: f.get(n) for n in
                         ["sensor_fresh", "north_m", "heading_rad", "yaw_rate_radps",
                          "fb_status", "fb_thrust_n", "true_heading_rad"]})
        f.close()
        return rows

    base = run(None, None)
    trip = run("fault_thruster_trip", [False, True] + [False] * 6)
    drop = run("fault_posref_dropout", [True])
    freeze = run("fault_heading_freeze", [True])
    nonfinite = run("fault_sensor_nonfinite", [True])
    checks = {
        "before the switch, as without it": all(trip[k] == base[k] for k in range(100)),
        "trip: thruster 2 reports tripped, others available":
            trip[150]["fb_status"][:6] == [0, 1, 0, 0, 0, 0],
        "trip: thruster 2 delivers no thrust": trip[150]["fb_thrust_n"][1] == 0.0
            and base[150]["fb_thrust_n"][1] > 0.0,
        "dropout: no sample after the switch": not any(r["sensor_fresh"][0] for r in drop[100:])
            and all(r["sensor_fresh"][0] for r in base),
        "freeze: the heading holds and the yaw rate reads 0":
            len({r["heading_rad"][0] for r in freeze[101:]}) == 1
            and all(r["yaw_rate_radps"][0] == 0.0 for r in freeze[101:])
            and len({r["heading_rad"][0] for r in base[101:]}) > 1,
        "non-finite: north reads NaN": all(r["north_m"][0] != r["north_m"][0]
                                           for r in nonfinite[100:]),
        "sensor faults leave the true state alone":
            freeze[150]["true_heading_rad"] == base[150]["true_heading_rad"],
    }
    for what, ok in checks.items():
        print(f"{what}: {ok}")
    return all(checks.values())


def main():
    what, args = sys.argv[1], sys.argv[2:]
    ok = {"validate": lambda: validate(args),
          "two-instances": lambda: two_instances(args[0]),
          "bad-inputs": lambda: bad_inputs(args[0], args[1]),
          "faults": lambda: faults(args[0])}[what]()
    print("PASS" if ok else "FAIL")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
