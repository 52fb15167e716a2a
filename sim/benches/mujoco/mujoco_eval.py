"""One evaluation of an exported heredity robot in MuJoCo: the episode of heredity's sim::evaluate, step for step.

    evaluate(xml, gait_csv, Config(...)) -> (speed cm/s, balance, cpu seconds)

The model (`analysis export-model`, or a sim bench's `--export-models`) carries the bodies, hinges, contacts
and the servo's constants; the gait file the joint targets at each control tick. As in heredity's episode,
every physics step first takes the control ticks and pose samples that are due, then sets each servo from
its target and the hinge's angle, then steps. The servo is either

- `exact`: heredity's law, torque = damping (clamp(gain (target - angle), +-speed limit) - speed), clipped at
  the stall torque, with the speed term in MuJoCo's velocity actuator (implicit under implicitfast) and the
  asked speed set every step; or
- `position`: the model's own position actuators (kp = damping x gain, kv = damping, the stall torque as the
  force range), whose targets only change at control ticks, so MuJoCo runs the steps between events in C.
  This is what a MuJoCo user would write; it lacks the motor's torque-speed line.

Speed is the core's straight-line x-y displacement over the episode (cm/s), balance 1 - mean(|roll| +
|pitch|) / 360 degrees over the 5-Hz samples, both ends included: heredity's definitions. A run that goes
non-finite, sinks a part 5 cm into the ground or moves a part faster than 10 m/s is a failure (NaN), as in
heredity (checked at every control tick and pose sample rather than every step).
"""

import dataclasses
import math
import time

import mujoco
import numpy as np

FELL_THROUGH_Z = -0.05
RUNAWAY_SPEED = 10.0

INTEGRATORS = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


@dataclasses.dataclass(frozen=True)
class Config:
    """How MuJoCo simulates: the step and integrator, the servo, and modelling choices to vary one at a time."""

    timestep: float = 0.001
    integrator: str = "implicitfast"
    servo: str = "exact"
    # Contact: None keeps MuJoCo's defaults (solref 0.02 1, pyramidal cone, condim 3).
    solref: tuple = None
    cone: str = None
    friction: float = None
    self_collisions: bool = True

    def label(self):
        parts = [f"{self.integrator} {self.timestep * 1000:g} ms", f"{self.servo} servo"]
        if self.solref is not None:
            parts.append(f"solref {self.solref[0]:g} {self.solref[1]:g}")
        if self.cone is not None:
            parts.append(f"{self.cone} cone")
        if self.friction is not None:
            parts.append(f"friction {self.friction:g}")
        if not self.self_collisions:
            parts.append("no self-collisions")
        return ", ".join(parts)


def numeric(model, name):
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if i < 0:
        raise ValueError(f"the model has no numeric {name}: not a heredity export")
    return float(model.numeric_data[model.numeric_adr[i]])


def read_gait(path):
    rows = [line for line in open(path) if not line.startswith("#")]
    header = rows[0].strip().split(",")
    data = np.array([[float(x) for x in r.split(",")] for r in rows[1:]], dtype=float).reshape(-1, len(header))
    return header[1:], data[:, 0], data[:, 1:]


def load(xml, config):
    model = mujoco.MjModel.from_xml_path(xml)
    model.opt.timestep = config.timestep
    model.opt.integrator = INTEGRATORS[config.integrator]
    if config.cone is not None:
        model.opt.cone = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}[config.cone]
    if config.solref is not None:
        model.geom_solref[:] = config.solref
    if config.friction is not None:
        model.geom_friction[:, 0] = config.friction
    if not config.self_collisions:
        robot = model.geom_contype != 1  # the ground's contype is 1, every robot geom's 3
        model.geom_contype[robot] = 2
        model.geom_conaffinity[robot] = 1
    return model


def rpy(q):
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    return roll, pitch


def evaluate(xml, gait_csv, config, duration=None):
    """(speed cm/s, balance, CPU seconds of the simulation) of one evaluation; NaN traits for a failed run."""
    model = load(xml, config)
    data = mujoco.MjData(model)
    names, times, targets = read_gait(gait_csv)
    joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names]
    if any(j < 0 for j in joints):
        raise ValueError(f"{xml}: the gait names joints the model does not have")
    qadr = model.jnt_qposadr[joints]
    actuators = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo{k}") for k in range(len(names))]
    gain = numeric(model, "heredity_servo_gain")
    limit = numeric(model, "heredity_servo_speed_limit")
    damping = numeric(model, "heredity_motor_damping")
    rate = numeric(model, "heredity_control_rate")
    sample_rate = numeric(model, "heredity_sample_rate")
    duration = numeric(model, "heredity_duration") if duration is None else duration
    if config.servo == "exact":
        # A velocity servo: force = damping (ctrl - speed), ctrl the asked speed.
        model.actuator_gainprm[actuators, 0] = damping
        model.actuator_biasprm[actuators, :3] = [0.0, 0.0, -damping]
        model.actuator_ctrllimited[actuators] = 0
    elif config.servo != "position":
        raise ValueError(f"unknown servo {config.servo!r}")
    dt = config.timestep
    steps = max(1, round(duration / dt))
    due = lambda k, r, t: k / r <= t + 1e-6 * dt  # noqa: E731  (heredity's test)
    mujoco.mj_forward(model, data)
    first = data.qpos[0:2].copy()
    tilt, samples = 0.0, 0
    next_sample, next_tick = 0, 0
    target = np.zeros(len(names))
    started = time.process_time()
    step = 0

    def failed():
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            return True
        if data.xipos[1:, 2].min() < FELL_THROUGH_Z:
            return True
        return np.linalg.norm(data.cvel[1:, 3:], axis=1).max() > RUNAWAY_SPEED

    while step < steps:
        t = step * dt
        # Checked at every control tick and pose sample (every step would cost more than the physics).
        if (due(next_sample, sample_rate, t) or due(next_tick, rate, t)) and failed():
            return math.nan, math.nan, time.process_time() - started
        while due(next_sample, sample_rate, t):
            r, p = rpy(data.qpos[3:7])
            tilt += abs(math.degrees(r)) + abs(math.degrees(p))
            samples += 1
            next_sample += 1
        while due(next_tick, rate, t):
            if next_tick < len(times):
                target = targets[next_tick]
            next_tick += 1
        if config.servo == "exact":
            data.ctrl[actuators] = np.clip(gain * (target - data.qpos[qadr]), -limit, limit)
            mujoco.mj_step(model, data)
            step += 1
        else:
            data.ctrl[actuators] = target
            # Up to the next event (tick or sample), in C.
            nxt = min(next_tick / rate, next_sample / sample_rate)
            n = max(1, min(steps - step, math.ceil((nxt - 1e-6 * dt) / dt - step)))
            mujoco.mj_step(model, data, nstep=n)
            step += n
    if failed():
        return math.nan, math.nan, time.process_time() - started
    cpu = time.process_time() - started
    end = steps * dt
    while due(next_sample, sample_rate, end):
        r, p = rpy(data.qpos[3:7])
        tilt += abs(math.degrees(r)) + abs(math.degrees(p))
        samples += 1
        next_sample += 1
    last = data.qpos[0:2]
    speed = 100.0 * math.hypot(last[0] - first[0], last[1] - first[1]) / end
    balance = 1.0 - tilt / (180.0 * 2.0 * samples) if samples else 1.0
    return speed, balance, cpu
