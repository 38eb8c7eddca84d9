#!/usr/bin/env python3
"""MuJoCo as the independent reference for rigkit-physics (issue 19).

Reads the MJCF models that `cargo test -p rigkit-physics --test mujoco` writes into models/
(the same bodies, masses, inertias and joint limits as rapier simulates), runs them in MuJoCo and
writes results.json beside this file:

  free_fall  a free capsule thrown upwards without ground: centre of mass against the closed form
  drops      each ragdoll released on its back 0.3 m above the ground: first ground contact, rest
             time, final body orientations (world quaternions, w x y z) and centre of mass
  arm        a fixed-base 3-link arm under PD torques tau = kp (target(t) - q) - kd qdot on every
             hinge: torques and angles at sample times

With --time it instead times a ragdoll's mj_step (steps per second) and prints one JSON line, for
`rigkit bench physics` to read in the same run.

Usage: python physics_reference.py            (writes results.json)
       python physics_reference.py --time MODEL.xml SECONDS
"""
import json
import math
import os
import sys
import time

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def free_fall():
    xml = """
<mujoco><option timestep="0.002" gravity="0 -9.81 0" integrator="RK4"/>
<worldbody><body name="b" pos="0 10 0"><freejoint/>
<inertial pos="0 0 0" mass="2" diaginertia="0.05 0.02 0.05"/>
<geom type="capsule" size="0.05 0.2" mass="0" contype="0" conaffinity="0"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    v0 = np.array([1.0, 4.0, -0.5])
    d.qvel[:3] = v0
    out = []
    for n in range(1, 501):
        mujoco.mj_step(m, d)
        if n % 50 == 0:
            t = n * m.opt.timestep
            closed = np.array([0.0, 10.0, 0.0]) + v0 * t + 0.5 * np.array([0, -9.81, 0]) * t * t
            out.append({"t": t, "pos": d.qpos[:3].tolist(), "closed_form": closed.tolist(),
                        "error": float(np.abs(d.qpos[:3] - closed).max())})
    return {"integrator": "RK4", "dt": 0.002, "v0": v0.tolist(), "samples": out}


def body_names(m):
    return [m.body(i).name for i in range(1, m.nbody)]


def drop(path):
    m = mujoco.MjModel.from_xml_string(open(path).read())
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ground = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    contact_time = None
    rest_time = None
    calm_since = None
    dt = m.opt.timestep
    steps = int(8.0 / dt)
    max_speed = 0.0
    for n in range(1, steps + 1):
        mujoco.mj_step(m, d)
        t = n * dt
        if contact_time is None:
            for c in d.contact[: d.ncon]:
                if (c.geom1 == ground or c.geom2 == ground) and c.dist <= 1e-3:
                    contact_time = t
                    break
        # fastest body point: |v| + |w| * reach, as rigkit measures it (reach from geom sizes)
        speed = 0.0
        for b in range(1, m.nbody):
            vel = np.zeros(6)
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_BODY, b, vel, 0)
            g = m.body_geomadr[b]
            reach = m.geom_size[g][0] + m.geom_size[g][1]
            speed = max(speed, np.linalg.norm(vel[3:]) + np.linalg.norm(vel[:3]) * reach)
        max_speed = max(max_speed, speed)
        if contact_time is not None and speed < 0.05:
            if calm_since is None:
                calm_since = t
            if t - calm_since >= 0.5:
                rest_time = calm_since
                break
        else:
            calm_since = None
    mass = m.body_mass[1:]
    com = (d.xipos[1:] * mass[:, None]).sum(0) / mass.sum()
    return {
        "model": os.path.basename(path),
        "bodies": body_names(m),
        "contact_time": contact_time,
        "rest_time": rest_time,
        "max_speed": max_speed,
        "final_quats_wxyz": d.xquat[1:].tolist(),
        "final_origins": d.xpos[1:].tolist(),
        "final_com": com.tolist(),
        "total_mass": float(mass.sum()),
    }


def arm(path, spec):
    m = mujoco.MjModel.from_xml_string(open(path).read())
    d = mujoco.MjData(m)
    kp = np.array(spec["kp"])
    kd = np.array(spec["kd"])
    amp = np.radians(np.array(spec["amplitude_deg"]))
    freq = np.array(spec["frequency_hz"])
    dt = m.opt.timestep
    out = []
    steps = int(spec["seconds"] / dt)
    every = int(round(spec["sample_every"] / dt))
    for n in range(steps):
        t = n * dt
        target = amp * np.sin(2 * math.pi * freq * t)
        tau = kp * (target - d.qpos) - kd * d.qvel
        d.qfrc_applied[:] = tau
        if n % every == 0:
            out.append({"t": t, "q": d.qpos.tolist(), "qdot": d.qvel.tolist(), "tau": tau.tolist()})
        mujoco.mj_step(m, d)
    return {"model": os.path.basename(path), "samples": out}


def timing(path, seconds):
    m = mujoco.MjModel.from_xml_string(open(path).read())
    d = mujoco.MjData(m)
    n = 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            mujoco.mj_step(m, d)
        n += 100
        if d.time > 4.0:
            mujoco.mj_resetData(m, d)
    el = time.perf_counter() - start
    return {"model": os.path.basename(path), "steps": n, "seconds": el, "steps_per_second": n / el,
            "integrator": "Euler (MuJoCo default)", "mujoco": mujoco.__version__}


def main():
    if len(sys.argv) >= 2 and sys.argv[1] == "--time":
        print(json.dumps(timing(sys.argv[2], float(sys.argv[3]) if len(sys.argv) > 3 else 2.0)))
        return
    models = os.path.join(HERE, "models")
    spec = json.load(open(os.path.join(models, "arm_pd.json")))
    res = {
        "mujoco": mujoco.__version__,
        "free_fall": free_fall(),
        "drops": [drop(os.path.join(models, f)) for f in sorted(os.listdir(models)) if f.startswith("drop_") and f.endswith(".xml")],
        "arm": arm(os.path.join(models, "arm_pd.xml"), spec),
    }
    with open(os.path.join(HERE, "results.json"), "w") as f:
        json.dump(res, f, indent=1)
    for dr in res["drops"]:
        print(dr["model"], "contact", dr["contact_time"], "rest", dr["rest_time"], "max speed %.2f" % dr["max_speed"])
    print("free fall worst error", max(s["error"] for s in res["free_fall"]["samples"]))


if __name__ == "__main__":
    main()
