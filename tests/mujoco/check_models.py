"""Loads exported robots in MuJoCo and in a URDF parser and checks them against what heredity simulates.

    python check_models.py DIR

For every DIR/NAME.expected.json (written by tests/tests/model_export_e2e.rs from heredity's own layout of
the body) it loads DIR/NAME.xml in MuJoCo and DIR/NAME.urdf with yourdfpy and checks: the total mass within
0.1 %; the hinges, their axes and their limits; every box's centre at the start pose within 1 mm; the
URDF's links and joints (names, parents, children, limits) and its boxes at the zero pose. With a "ground"
in the expected file, the model's ground too: gravity, the friction of every ground geom, the ground's height
at sample points (a ray cast down in MuJoCo, within 0.1 mm) and no robot box in it at the start. Prints one
line per robot and exits 1 naming every mismatch.
"""

import json
import pathlib
import sys

import mujoco
import numpy as np
import yourdfpy

MASS_TOLERANCE = 1e-3
POSITION_TOLERANCE = 1e-3
HEIGHT_TOLERANCE = 1e-4


def check_mjcf(path, expected, problems):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mass = float(model.body_mass.sum())
    if abs(mass - expected["mass"]) > MASS_TOLERANCE * expected["mass"]:
        problems.append(f"MuJoCo total mass {mass} kg, heredity {expected['mass']} kg")
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    if len(hinges) != len(expected["hinges"]):
        problems.append(f"MuJoCo has {len(hinges)} hinges, heredity {len(expected['hinges'])}")
    for h in expected["hinges"]:
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, h["name"])
        if j < 0:
            problems.append(f"MuJoCo has no joint {h['name']}")
            continue
        if not model.jnt_limited[j] or not np.allclose(model.jnt_range[j], [h["lower"], h["upper"]], atol=1e-12):
            problems.append(f"{h['name']}: MuJoCo range {model.jnt_range[j]}, heredity {h['lower']}..{h['upper']}")
        if not np.allclose(data.xaxis[j], h["axis"], atol=1e-9):
            problems.append(f"{h['name']}: MuJoCo axis {data.xaxis[j]}, heredity {h['axis']}")
        if not np.allclose(data.xanchor[j], h["anchor"], atol=POSITION_TOLERANCE):
            problems.append(f"{h['name']}: MuJoCo anchor {data.xanchor[j]}, heredity {h['anchor']}")
    for b in expected["boxes"]:
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, b["name"])
        if g < 0:
            problems.append(f"MuJoCo has no geom {b['name']}")
            continue
        gap = float(np.linalg.norm(data.geom_xpos[g] - b["centre"]))
        if gap > POSITION_TOLERANCE:
            problems.append(f"{b['name']}: MuJoCo puts it {gap * 1000:.3f} mm from heredity's start pose")
        if not np.allclose(model.geom_size[g], b["half"], atol=1e-12):
            problems.append(f"{b['name']}: MuJoCo size {model.geom_size[g]}, heredity {b['half']}")
    if "ground" in expected:
        check_ground(model, data, expected["ground"], problems)
    return mass, len(hinges)


def check_ground(model, data, ground, problems):
    if not np.allclose(model.opt.gravity, ground["gravity"], atol=1e-12):
        problems.append(f"MuJoCo gravity {model.opt.gravity}, heredity {ground['gravity']}")
    statics = [g for g in range(model.ngeom) if model.geom_bodyid[g] == 0]
    for g in statics:
        friction = float(model.geom_friction[g][0])
        if abs(friction - ground["friction"]) > 1e-12:
            problems.append(f"ground geom {g}: MuJoCo friction {friction}, heredity {ground['friction']}")
        if ground["friction"] != 1.0 and model.geom_priority[g] <= 0:
            problems.append(f"ground geom {g}: its friction is not the contact's (no priority over the robot's)")
    hit = np.zeros(1, dtype=np.int32)
    for x, y, height in ground["samples"]:
        top = height + 1.0
        dist = mujoco.mj_ray(model, data, np.array([x, y, top]), np.array([0.0, 0.0, -1.0]), None, 1, -1, hit)
        if dist < 0 or model.geom_bodyid[hit[0]] != 0:
            problems.append(f"no ground under ({x}, {y}) in MuJoCo")
        elif abs(top - dist - height) > HEIGHT_TOLERANCE:
            problems.append(f"ground at ({x}, {y}): MuJoCo {top - dist:.6f} m, heredity {height:.6f} m")
    for c in data.contact[: data.ncon]:
        if 0 in (model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]) and c.dist < -POSITION_TOLERANCE:
            problems.append(f"a box starts {-c.dist * 1000:.3f} mm inside the ground")


def check_urdf(path, expected, problems):
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    if not robot.validate():
        problems.append(f"yourdfpy finds {path.name} invalid: {robot.errors}")
    links = sorted(robot.link_map)
    if links != sorted(expected["links"]):
        problems.append(f"URDF links {links}, heredity {sorted(expected['links'])}")
    joints = {name: j for name, j in robot.joint_map.items()}
    if sorted(joints) != sorted(h["name"] for h in expected["hinges"]):
        problems.append(f"URDF joints {sorted(joints)}, heredity {[h['name'] for h in expected['hinges']]}")
    for h in expected["hinges"]:
        j = joints.get(h["name"])
        if j is None:
            continue
        if j.type != "revolute" or (j.parent, j.child) != (h["parent"], h["child"]):
            problems.append(f"{h['name']}: URDF {j.type} {j.parent} -> {j.child}, heredity {h['parent']} -> {h['child']}")
        if abs(j.limit.lower - h["lower"]) > 1e-12 or abs(j.limit.upper - h["upper"]) > 1e-12:
            problems.append(f"{h['name']}: URDF limits {j.limit.lower}..{j.limit.upper}")
    mass = sum(link.inertial.mass for link in robot.link_map.values() if link.inertial is not None)
    if abs(mass - expected["mass"]) > MASS_TOLERANCE * expected["mass"]:
        problems.append(f"URDF total mass {mass} kg, heredity {expected['mass']} kg")
    # The root link sits at the core's start position; every box is placed through the joints at zero.
    root = np.eye(4)
    root[:3, 3] = expected["core"]
    centres = {}
    for name, link in robot.link_map.items():
        pose = root @ robot.get_transform(name, robot.base_link)
        for c in link.collisions:
            centres[c.name] = (pose @ c.origin)[:3, 3]
    for b in expected["boxes"]:
        if b["name"] not in centres:
            problems.append(f"URDF has no collision box {b['name']}")
            continue
        gap = float(np.linalg.norm(centres[b["name"]] - b["centre"]))
        if gap > POSITION_TOLERANCE:
            problems.append(f"{b['name']}: URDF puts it {gap * 1000:.3f} mm from heredity's start pose")


def main():
    folder = pathlib.Path(sys.argv[1])
    failed = False
    found = sorted(folder.glob("*.expected.json"))
    if not found:
        print(f"no *.expected.json in {folder}", file=sys.stderr)
        sys.exit(2)
    for path in found:
        name = path.name.removesuffix(".expected.json")
        expected = json.loads(path.read_text())
        problems = []
        mass, hinges = check_mjcf(folder / f"{name}.xml", expected, problems)
        check_urdf(folder / f"{name}.urdf", expected, problems)
        verdict = "ok" if not problems else "MISMATCH"
        print(f"{name}: {verdict} (MuJoCo {mujoco.__version__}: {mass:.4f} kg, {hinges} hinges, {len(expected['boxes'])} boxes)")
        for p in problems:
            print(f"  {p}")
        failed |= bool(problems)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
