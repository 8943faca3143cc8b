"""OpenSim's own check of an `sts-lab export opensim` folder against the prediction it came from.

Loads model.osim with OpenSim, runs its InverseDynamicsTool on coordinates.mot with the external
loads, and compares:
  - the joint moments with torques.csv's net moments (the model lumps both legs, so its moments
    are twice torques.csv's per-leg values), within --moment-tolerance N m at every sample. At
    the joins of the composite paths (path_joins.csv) the prediction's acceleration may step, so
    its moment has two one-sided values; there OpenSim's moment must lie between them (within the
    tolerance), as the value of any twice-differentiable fit of the coordinates does;
  - the model's mass with summary.toml's [model] mass_kg;
  - the model's centre of mass, at every sample of paths.csv, with paths.csv's com_x_m, com_y_m;
  - for a Chapter 5 case (muscle_lengths.sto present): each path actuator's length, at every
    sample of muscle_lengths.sto, with sts-lab's path length, within --length-tolerance m. The
    quadriceps wrap the patella cylinder, which OpenSim fixes at its sitting place while sts-lab's
    pulley moves it with the knee: for them only the sitting sample is checked, and the largest
    difference over the motion is printed.

Usage: python opensim_check.py EXPORT_DIR CASE_DIR [--moment-tolerance 1.0] [--length-tolerance 1e-3]
Prints one line per check and exits 1 when any fails. OpenSim writes its log in EXPORT_DIR.
"""

import argparse
import csv
import os
import sys
import tomllib

import opensim as osim

JOINTS = [("ankle_angle", "ankle"), ("knee_angle", "knee"), ("hip_flexion", "hip")]


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def inverse_dynamics(export_dir):
    """Run the exported InverseDynamicsTool setup; return {time index in ms: [moments]}."""
    tool = osim.InverseDynamicsTool("inverse_dynamics_setup.xml")
    if not tool.run():
        sys.exit("OpenSim's InverseDynamicsTool failed")
    table = osim.TimeSeriesTable("inverse_dynamics.sto")
    labels = list(table.getColumnLabels())
    columns = [labels.index(f"{c}_moment") for c, _ in JOINTS]
    times = table.getIndependentColumn()
    out = {}
    for i, t in enumerate(times):
        row = table.getRowAtIndex(i)
        out[round(t * 1000)] = [row[k] for k in columns]
    return out


def joins(export_dir):
    """{time index in ms: per joint (low, high) of the two one-sided moments, both legs}."""
    sides = {}
    for r in read_csv(os.path.join(export_dir, "path_joins.csv")):
        sides.setdefault(round(float(r["t_s"]) * 1000), []).append(
            [2.0 * float(r[f"{name}_net_nm"]) for _, name in JOINTS])
    return {t: [(min(a, b), max(a, b)) for a, b in zip(*v)] for t, v in sides.items()}


def check_moments(case_dir, moments, steps, tolerance):
    worst = [0.0, 0.0, 0.0]
    at = [0.0, 0.0, 0.0]
    rows = read_csv(os.path.join(case_dir, "torques.csv"))
    for r in rows:
        t = float(r["t_s"])
        k = round(t * 1000)
        got = moments[k]
        for j, (_, name) in enumerate(JOINTS):
            if k in steps:
                lo, hi = steps[k][j]
                d = max(lo - got[j], got[j] - hi, 0.0)
            else:
                d = abs(got[j] - 2.0 * float(r[f"{name}_net_nm"]))
            if d > worst[j]:
                worst[j], at[j] = d, t
    for k, bounds in sorted(steps.items()):
        got = moments[k]
        cells = ", ".join(f"{n} {g:.2f} in [{lo:.2f}, {hi:.2f}]" for (_, n), g, (lo, hi) in zip(JOINTS, got, bounds))
        print(f"  at the path join {k / 1000:.3f} s (N m, both legs): {cells}")
    ok = max(worst) <= tolerance
    detail = ", ".join(f"{n} {w:.3f} N m at {a:.2f} s" for (_, n), w, a in zip(JOINTS, worst, at))
    print(f"[{'PASS' if ok else 'FAIL'}] inverse dynamics vs torques.csv (x2 legs) over {len(rows)} samples, "
          f"largest difference: {detail} (tolerance {tolerance} N m)")
    return ok


def check_mass_and_com(case_dir, model):
    state = model.initSystem()
    with open(os.path.join(case_dir, "summary.toml"), "rb") as f:
        mass = tomllib.load(f)["model"]["mass_kg"]
    got = model.getTotalMass(state)
    mass_ok = abs(got - mass) <= 1e-9 * mass
    print(f"[{'PASS' if mass_ok else 'FAIL'}] model mass {got:.6f} kg, prediction {mass:.6f} kg")
    coords = [model.getCoordinateSet().get(c) for c, _ in JOINTS]
    worst = 0.0
    rows = read_csv(os.path.join(case_dir, "paths.csv"))
    for r in rows:
        for c, (_, name) in zip(coords, JOINTS):
            c.setValue(state, float(r[f"{name}_deg"]) * 3.141592653589793 / 180.0, False)
        model.assemble(state)
        model.realizePosition(state)
        p = model.calcMassCenterPosition(state)
        worst = max(worst, abs(p.get(0) - float(r["com_x_m"])), abs(p.get(1) - float(r["com_y_m"])))
    # paths.csv holds the angles to 1e-4 deg and the CoM to 1e-6 m
    com_ok = worst <= 1e-4
    print(f"[{'PASS' if com_ok else 'FAIL'}] centre of mass vs paths.csv over {len(rows)} samples, "
          f"largest difference {worst * 1000:.4f} mm (tolerance 0.1 mm)")
    return mass_ok and com_ok


def read_storage(path):
    """(column names, rows of floats) of an OpenSim .sto/.mot written by sts-lab."""
    with open(path) as f:
        lines = f.read().splitlines()
    start = lines.index("endheader") + 1
    names = lines[start].split("\t")
    return names, [[float(c) for c in l.split("\t")] for l in lines[start + 1:] if l.strip()]


def set_pose(model, state, coords, degrees):
    for c, d in zip(coords, degrees):
        c.setValue(state, d * 3.141592653589793 / 180.0, False)
    model.assemble(state)
    model.realizePosition(state)


def check_muscle_lengths(model, tolerance):
    """Each path actuator's length against muscle_lengths.sto; True when every check passes."""
    names, rows = read_storage("muscle_lengths.sto")
    _, c_rows = read_storage("coordinates.mot")
    pose = {round(r[0] * 1000): r[1:] for r in c_rows}
    state = model.initSystem()
    coords = [model.getCoordinateSet().get(c) for c, _ in JOINTS]
    forces = model.getForceSet()
    paths = {m: osim.PathActuator.safeDownCast(forces.get(m)).getGeometryPath() for m in names[1:]}
    wraps = {m: [p.getWrapSet().get(i).getWrapObjectName() for i in range(p.getWrapSet().getSize())]
             for m, p in paths.items()}
    patella = {m for m, w in wraps.items() if any(n.endswith("_patella") for n in w)}
    worst = {m: (0.0, 0.0) for m in names[1:]}
    sitting = {}
    for r in rows:
        set_pose(model, state, coords, pose[round(r[0] * 1000)])
        for m, want in zip(names[1:], r[1:]):
            d = abs(paths[m].getLength(state) - want)
            if r is rows[0]:
                sitting[m] = d
            if d > worst[m][0]:
                worst[m] = (d, r[0])
    ok = True
    for m in names[1:]:
        checked = sitting[m] if m in patella else worst[m][0]
        passed = checked <= tolerance
        ok = ok and passed
        what = "at the sitting sample" if m in patella else f"over {len(rows)} samples"
        extra = f"; over the motion {worst[m][0] * 1000:.2f} mm at {worst[m][1]:.2f} s (the pulley moves)" if m in patella else ""
        print(f"[{'PASS' if passed else 'FAIL'}] {m} path length vs sts-lab {what}: {checked * 1000:.3f} mm"
              f" (tolerance {tolerance * 1000:g} mm){extra}")
    return ok


def main():
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("export_dir")
    a.add_argument("case_dir")
    a.add_argument("--moment-tolerance", type=float, default=1.0)
    a.add_argument("--length-tolerance", type=float, default=1e-3)
    args = a.parse_args()
    case_dir = os.path.abspath(args.case_dir)
    os.chdir(args.export_dir)
    model = osim.Model("model.osim")
    ok = check_mass_and_com(case_dir, model)
    ok = check_moments(case_dir, inverse_dynamics("."), joins("."), args.moment_tolerance) and ok
    if os.path.exists("muscle_lengths.sto"):
        ok = check_muscle_lengths(osim.Model("model.osim"), args.length_tolerance) and ok
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
