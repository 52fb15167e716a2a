"""Time Revolve2 1.2.4 (MuJoCo) on 30-second evaluations of given modular-robot bodies.

This is the Python reference point for the Rust simulator's speed: the same bodies,
evaluated one robot per scene, one simulator, on one pinned core.

Install (outside the repository)::

    python3 -m venv /work/revolve2-venv
    /work/revolve2-venv/bin/pip install \
        revolve2-modular-robot==1.2.4 revolve2-modular-robot-simulation==1.2.4 \
        revolve2-mujoco-simulator==1.2.4 revolve2-standards==1.2.4 \
        revolve2-simulation==1.2.4

(The MuJoCo simulator is published on PyPI as ``revolve2-mujoco-simulator``; it pins
``mujoco==2.3.7`` and ``dm-control==1.0.14``.)

Run, from the repository root::

    OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
    taskset -c 1 /work/revolve2-venv/bin/python sim/benches/revolve2/revolve2_timing.py \
        /tmp/rv-bodies --runs 3

Input: a directory of body files ``NAME.json`` plus ``index.tsv`` (name, modules, joints).
A body file is a JSON tree of nodes ``{"module": core|brick|joint, "rotation": deg,
"children": {slot: node}}``. Core slots front/left/back/right, brick slots
front/left/right, joint slot front. Each node maps onto a Revolve2 v2 module; children
of the core go on the bottom-centre attachment point of the matching ``CoreV2`` face,
as in Revolve2's standard v2 robots.

Each evaluation is one ``simulate_scenes`` call with ``LocalSimulator(headless=True,
num_simulators=1)``, Revolve2's standard batch parameters (30 s, 1 ms step, 20 Hz
control, 5 Hz sampling), flat terrain and a ``BrainCpgNetworkNeighborRandom`` brain
seeded from the body name. With one simulator Revolve2 simulates in-process; CPU time is
nevertheless counted as ``getrusage`` user+system time of this process plus its
children, and the children's share is reported so that this can be checked.

Per evaluation three phases are timed: the whole call, the part of it spent building
the scene (``to_batch`` and the MJCF/MuJoCo compilation in ``scene_to_model``, measured
by wrapping that function), and the rest ("simulate only", i.e. the stepping loop with
its control and sampling). Per body, the median over ``--runs`` evaluations is printed,
then per size the median over the bodies of that size. Rows are also written as TSV.
"""

import os

# Single-threaded maths libraries; must be set before numpy is imported.
os.environ.update({var: os.environ.get(var, "1") for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")})

import argparse
import json
import math
import resource
import statistics
import sys
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

import revolve2.simulators.mujoco_simulator._simulate_scene as rv_simulate_scene
from revolve2.modular_robot import ModularRobot
from revolve2.modular_robot.body import RightAngles
from revolve2.modular_robot.body.base import Body
from revolve2.modular_robot.body.v2 import ActiveHingeV2, BodyV2, BrickV2
from revolve2.modular_robot.brain import Brain, BrainInstance
from revolve2.modular_robot.brain.cpg import BrainCpgNetworkNeighborRandom
from revolve2.modular_robot_simulation import ModularRobotScene, simulate_scenes
from revolve2.simulators.mujoco_simulator import LocalSimulator
from revolve2.standards import terrains
from revolve2.standards.simulation_parameters import make_standard_batch_parameters

SIMULATION_TIME_S = 30
ROTATIONS = {
    0: RightAngles.DEG_0,
    90: RightAngles.DEG_90,
    180: RightAngles.DEG_180,
    270: RightAngles.DEG_270,
}
CORE_FACES = {"front": "front_face", "left": "left_face", "back": "back_face", "right": "right_face"}
CORE_FACE_POINT = "bottom"  # Revolve2's standard v2 robots attach limbs here.
BRICK_SLOTS = ("front", "left", "right")
RESULT_COLUMNS = ("name", "modules", "joints", "runs", "cpu_s", "wall_s", "build_cpu_s",
                "sim_cpu_s", "sim_wall_s", "child_cpu_s", "control_calls",
                "displacement_m", "grid_collisions")


# ---------------------------------------------------------------------------------
# Body conversion
# ---------------------------------------------------------------------------------

def _rotate(v: np.ndarray, axis: np.ndarray, degrees: int) -> np.ndarray:
    """Rotate integer vector ``v`` about unit ``axis`` by a multiple of 90 degrees."""
    c = round(math.cos(math.radians(degrees)))
    s = round(math.sin(math.radians(degrees)))
    return v * c + s * np.cross(axis, v) + (1 - c) * np.dot(axis, v) * axis


@dataclass
class ConvertedBody:
    """A Revolve2 body plus what the conversion noticed."""

    body: BodyV2
    modules: int
    joints: int
    grid_collisions: list[str]
    genes: list  # (hinge, oscillator dict) for each joint whose node carries heredity's oscillator genes


def convert_body(tree: dict) -> ConvertedBody:
    """Build a ``BodyV2`` from a body-file tree.

    Every module of the tree is attached, even if it lands on an occupied cell of the
    integer grid Revolve2's body development uses (one cell per module, core at the
    origin); such overlaps are returned so they can be reported.
    """
    if tree["module"] != "core":
        raise ValueError("the root of a body must be the core")
    body = BodyV2()
    occupied = {(0, 0, 0): "core"}
    collisions: list[str] = []
    counts = {"modules": 1, "joints": 0}
    genes: list = []

    def make(node: dict):
        rotation = ROTATIONS[node.get("rotation", 0) % 360]
        kind = node["module"]
        if kind == "brick":
            return BrickV2(rotation)
        if kind == "joint":
            counts["joints"] += 1
            hinge = ActiveHingeV2(rotation)
            if "oscillator" in node:
                genes.append((hinge, node["oscillator"]))
            return hinge
        raise ValueError(f"unexpected module kind {kind!r} below the core")

    def attach(parent, kind: str, slot: str, child_node: dict):
        child = make(child_node)
        if kind == "core":
            setattr(getattr(parent, CORE_FACES[slot]), CORE_FACE_POINT, child)
        elif kind == "brick":
            if slot not in BRICK_SLOTS:
                raise ValueError(f"brick has no slot {slot!r}")
            setattr(parent, slot, child)
        else:
            if slot != "front":
                raise ValueError(f"joint has no slot {slot!r}")
            parent.attachment = child
        return child

    def walk(node: dict, module, pos, forward, up, path: str):
        left = np.cross(up, forward)
        directions = {"front": forward, "left": left, "right": -left, "back": -forward}
        for slot, child_node in node.get("children", {}).items():
            counts["modules"] += 1
            child = attach(module, node["module"], slot, child_node)
            child_forward = directions[slot]
            child_up = _rotate(up, child_forward, child_node.get("rotation", 0))
            child_pos = pos + child_forward
            child_path = f"{path}/{slot}"
            key = tuple(int(x) for x in child_pos)
            if key in occupied:
                collisions.append(f"{child_path} ({child_node['module']}) on {occupied[key]} at {key}")
            else:
                occupied[key] = child_path
            walk(child_node, child, child_pos, child_forward, child_up, child_path)

    walk(tree, body.core_v2, np.zeros(3, dtype=int), np.array([1, 0, 0]), np.array([0, 0, 1]), "core")
    return ConvertedBody(body, counts["modules"], counts["joints"], collisions, genes)


# ---------------------------------------------------------------------------------
# Instrumentation
# ---------------------------------------------------------------------------------

def cpu_seconds() -> tuple[float, float]:
    """User+system CPU seconds of this process and of its waited-for children."""
    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime, children.ru_utime + children.ru_stime


class BuildTimer:
    """Wraps Revolve2's ``scene_to_model`` to note when scene building has finished."""

    def __init__(self) -> None:
        self.done_cpu = 0.0
        self.done_wall = 0.0
        self._original = rv_simulate_scene.scene_to_model

    def __enter__(self) -> "BuildTimer":
        def timed(*args, **kwargs):
            result = self._original(*args, **kwargs)
            self.done_cpu = sum(cpu_seconds())
            self.done_wall = time.perf_counter()
            return result

        rv_simulate_scene.scene_to_model = timed
        return self

    def __exit__(self, *exc) -> None:
        rv_simulate_scene.scene_to_model = self._original


class CountingBrain(Brain):
    """Delegates to another brain and counts control calls (one per 50 ms of sim time)."""

    def __init__(self, inner: Brain) -> None:
        self.inner = inner
        self.calls = 0

    def make_instance(self) -> BrainInstance:
        inner_instance = self.inner.make_instance()
        brain = self

        class Instance(BrainInstance):
            def control(self, dt, sensor_state, control_interface) -> None:
                brain.calls += 1
                inner_instance.control(dt, sensor_state, control_interface)

        return Instance()


class OscillatorBrain(Brain):
    """Drives each hinge by heredity's oscillator genes, as heredity does: at every control tick the target
    is amplitude * sin(2 pi (t / period - phase)) * pi/4 rad (``robot::brain::Oscillator``)."""

    def __init__(self, genes: list) -> None:
        self.genes = genes

    def make_instance(self) -> BrainInstance:
        genes = self.genes

        class Instance(BrainInstance):
            def __init__(self) -> None:
                self.t = 0.0

            def control(self, dt, sensor_state, control_interface) -> None:
                for hinge, o in genes:
                    phase = 2 * math.pi * (self.t / o["period"] - o["phase"])
                    control_interface.set_active_hinge_target(hinge, o["amplitude"] * math.sin(phase) * math.pi / 4)
                self.t += dt

        return Instance()


def count_mj_steps(body: Body, seed: int, timestep: float | None = None, genes: list | None = None) -> int:
    """Untimed check: run one evaluation counting ``mujoco.mj_step`` calls."""
    original = mujoco.mj_step
    steps = 0

    def counting(model, data, *args):
        nonlocal steps
        steps += 1
        original(model, data, *args)

    mujoco.mj_step = counting
    try:
        evaluate(body, seed, timestep, genes)
    finally:
        mujoco.mj_step = original
    return steps


# ---------------------------------------------------------------------------------
# Evaluation
# ---------------------------------------------------------------------------------

@dataclass
class Evaluation:
    cpu_s: float
    wall_s: float
    build_cpu_s: float
    sim_cpu_s: float
    sim_wall_s: float
    child_cpu_s: float
    control_calls: int
    displacement_m: float


def evaluate(body: Body, seed: int, timestep: float | None = None, genes: list | None = None) -> Evaluation:
    """One 30-s evaluation of ``body`` on flat ground, timed; driven by ``genes`` if given, else by a
    random CPG network seeded with ``seed``."""
    inner = OscillatorBrain(genes) if genes else BrainCpgNetworkNeighborRandom(body, np.random.default_rng(seed))
    brain = CountingBrain(inner)
    robot = ModularRobot(body, brain)
    scene = ModularRobotScene(terrain=terrains.flat())
    scene.add_robot(robot)
    simulator = LocalSimulator(headless=True, num_simulators=1)
    parameters = make_standard_batch_parameters(simulation_time=SIMULATION_TIME_S)
    if timestep is not None:
        parameters.simulation_timestep = timestep

    with BuildTimer() as build:
        own0, children0 = cpu_seconds()
        wall0 = time.perf_counter()
        states = simulate_scenes(simulator, parameters, scene)
        wall1 = time.perf_counter()
        own1, children1 = cpu_seconds()

    start = states[0].get_modular_robot_simulation_state(robot).get_pose().position
    end = states[-1].get_modular_robot_simulation_state(robot).get_pose().position
    total_cpu = (own1 + children1) - (own0 + children0)
    build_cpu = build.done_cpu - (own0 + children0)
    return Evaluation(
        cpu_s=total_cpu,
        wall_s=wall1 - wall0,
        build_cpu_s=build_cpu,
        sim_cpu_s=total_cpu - build_cpu,
        sim_wall_s=wall1 - build.done_wall,
        child_cpu_s=children1 - children0,
        control_calls=brain.calls,
        displacement_m=math.hypot(end.x - start.x, end.y - start.y),
    )


def read_index(body_dir: Path) -> list[tuple[str, int, int]]:
    lines = (body_dir / "index.tsv").read_text().splitlines()
    header, rows = lines[0].split("\t"), [line.split("\t") for line in lines[1:] if line.strip()]
    if header[:3] != ["name", "modules", "joints"]:
        raise ValueError(f"unexpected index.tsv header {header}")
    return [(name, int(modules), int(joints)) for name, modules, joints, *_ in rows]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("body_dir", type=Path, help="directory with NAME.json files and index.tsv")
    parser.add_argument("--runs", type=int, default=3, help="timed evaluations per body (median is kept)")
    parser.add_argument("--runs-large", type=int, default=None,
                        help="timed evaluations for bodies with >= --large modules (default: --runs)")
    parser.add_argument("--large", type=int, default=40, help="module count from which --runs-large applies")
    parser.add_argument("--only", nargs="*", default=None, help="evaluate only these body names")
    parser.add_argument("--output", type=Path, default=Path("/tmp/revolve2-results.tsv"))
    parser.add_argument("--timestep", type=float, default=None,
                        help="MuJoCo step (s) instead of the standard 1 ms, to check how the displacements converge")
    parser.add_argument("--brain", choices=("random", "genes"), default="random",
                        help="random: Revolve2's seeded random CPG network; genes: the body files' own "
                             "oscillator genes (every joint must carry one)")
    parser.add_argument("--no-step-check", action="store_true",
                        help="skip the untimed mj_step count on the first body")
    args = parser.parse_args()

    affinity = os.sched_getaffinity(0)
    params = make_standard_batch_parameters()
    print(f"# mujoco {mujoco.__version__}; CPU affinity {sorted(affinity)}; "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    print(f"# standard parameters: simulation_time={params.simulation_time} s, "
          f"timestep={params.simulation_timestep} s, control={params.control_frequency} Hz, "
          f"sampling={params.sampling_frequency} Hz; using simulation_time={SIMULATION_TIME_S} s", flush=True)
    if len(affinity) != 1:
        print("# warning: not pinned to one core (use taskset -c N)", file=sys.stderr)

    index = read_index(args.body_dir)
    if args.only:
        index = [row for row in index if row[0] in args.only]

    results = []
    started = time.perf_counter()
    print("\t".join(RESULT_COLUMNS), flush=True)
    for position, (name, modules, joints) in enumerate(index):
        converted = convert_body(json.loads((args.body_dir / f"{name}.json").read_text()))
        if (converted.modules, converted.joints) != (modules, joints):
            print(f"# warning: {name}: index says {modules}/{joints}, tree has "
                  f"{converted.modules}/{converted.joints}", file=sys.stderr)
        for collision in converted.grid_collisions:
            print(f"# grid collision in {name}: {collision}", flush=True)
        seed = zlib.crc32(name.encode())
        genes = None
        if args.brain == "genes":
            if len(converted.genes) != converted.joints:
                raise ValueError(f"{name}: {converted.joints} joints but {len(converted.genes)} carry oscillator genes")
            genes = converted.genes

        if position == 0 and not args.no_step_check:
            steps = count_mj_steps(converted.body, seed, args.timestep, genes)
            print(f"# step check ({name}, untimed): {steps} mj_step calls for {SIMULATION_TIME_S} s", flush=True)

        runs = args.runs
        if args.runs_large is not None and modules >= args.large:
            runs = args.runs_large
        evaluations = [evaluate(converted.body, seed, args.timestep, genes) for _ in range(runs)]

        def median(field: str) -> float:
            return statistics.median(getattr(e, field) for e in evaluations)

        row = dict(
            name=name, modules=modules, joints=joints, runs=runs,
            cpu_s=median("cpu_s"), wall_s=median("wall_s"), build_cpu_s=median("build_cpu_s"),
            sim_cpu_s=median("sim_cpu_s"), sim_wall_s=median("sim_wall_s"),
            child_cpu_s=max(e.child_cpu_s for e in evaluations),
            control_calls=min(e.control_calls for e in evaluations),
            displacement_m=evaluations[0].displacement_m,
            grid_collisions=len(converted.grid_collisions),
        )
        if len({round(e.displacement_m, 9) for e in evaluations}) > 1:
            print(f"# note: {name}: displacement differs between runs: "
                  f"{[round(e.displacement_m, 4) for e in evaluations]}", flush=True)
        results.append(row)
        print("\t".join(_fmt(row[key]) for key in RESULT_COLUMNS), flush=True)

    print(f"# total wall time {time.perf_counter() - started:.1f} s; "
          f"load average {os.getloadavg()[0]:.2f}", flush=True)
    print("\n# per size: median over bodies of the per-body medians")
    print("modules\tbodies\tjoints\tcpu_s\twall_s\tsim_cpu_s\tbuild_cpu_s")
    for size in sorted({row["modules"] for row in results}):
        rows = [row for row in results if row["modules"] == size]
        cells = [size, len(rows)] + [statistics.median(r[k] for r in rows)
                                     for k in ("joints", "cpu_s", "wall_s", "sim_cpu_s", "build_cpu_s")]
        print("\t".join(_fmt(c) for c in cells))

    with args.output.open("w") as out:
        out.write("\t".join(RESULT_COLUMNS) + "\n")
        for row in results:
            out.write("\t".join(_fmt(row[key]) for key in RESULT_COLUMNS) + "\n")
    print(f"# wrote {args.output}")
    return 0


def _fmt(value) -> str:
    return f"{value:.4f}" if isinstance(value, float) else str(value)


if __name__ == "__main__":
    sys.exit(main())
