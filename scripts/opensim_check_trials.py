"""OpenSim's own reading of an `sts-lab export opensim --ingest` folder.

For every trial: OpenSim reads its markers (`<P>_<T>.trc`, TRCFileAdapter) and its external loads
(`<P>_<T>_external_loads.xml` with the `.mot` it names); the markers are the lab's eight landmarks
at the marker rate, and the loads weigh the participant: over the last second (quiet standing)
the feet carry the body weight, and over the first half second (quiet sitting) feet and seat
together do, each within --weight-tolerance of participants.csv's mass x 9.81 m/s^2.

Usage: python opensim_check_trials.py EXPORT_DIR RAW_DIR [--weight-tolerance 0.03]
Prints one line per trial and exits 1 when any fails.
"""

import argparse
import csv
import glob
import os
import sys

import opensim as osim

GRAVITY_M_S2 = 9.81


def column(table, name):
    return list(table.getDependentColumn(name).to_numpy())


def check_trial(trc_path, masses, tolerance):
    stem = os.path.basename(trc_path)[: -len(".trc")]
    markers = osim.TimeSeriesTableVec3(trc_path)
    frames, count = markers.getNumRows(), markers.getNumColumns()
    loads_xml = os.path.join(os.path.dirname(trc_path), f"{stem}_external_loads.xml")
    loads = osim.ExternalLoads(loads_xml, True)
    names = sorted(loads.get(i).getName() for i in range(loads.getSize()))
    table = osim.TimeSeriesTable(os.path.join(os.path.dirname(trc_path), loads.getDataFileName()))
    times = list(table.getIndependentColumn())
    rate = (len(times) - 1) / (times[-1] - times[0])
    feet, seat = column(table, "feet_force_vy"), column(table, "seat_force_vy")
    weight = masses[stem.split("_")[0]] * GRAVITY_M_S2
    standing = feet[-int(rate):]
    sitting = [f + s for f, s in zip(feet[: int(rate / 2)], seat[: int(rate / 2)])]
    mean = lambda v: sum(v) / len(v)
    errors = [abs(mean(standing) - weight) / weight, abs(mean(sitting) - weight) / weight]
    ok = count == 8 and frames > 0 and names == ["feet", "seat"] and max(errors) <= tolerance
    print(f"[{'PASS' if ok else 'FAIL'}] {stem}: {count} markers x {frames} frames; loads {names}; "
          f"standing on the feet {mean(standing):.1f} N, sitting on feet and seat {mean(sitting):.1f} N, "
          f"body weight {weight:.1f} N (tolerance {tolerance:.0%})")
    return ok


def main():
    a = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    a.add_argument("export_dir")
    a.add_argument("raw_dir")
    a.add_argument("--weight-tolerance", type=float, default=0.03)
    args = a.parse_args()
    with open(os.path.join(args.raw_dir, "participants.csv"), newline="") as f:
        masses = {r["participant"]: float(r["mass_kg"]) for r in csv.DictReader(f)}
    trials = sorted(glob.glob(os.path.join(os.path.abspath(args.export_dir), "*.trc")))
    os.chdir(args.export_dir)  # OpenSim writes its log here
    results = [check_trial(t, masses, args.weight_tolerance) for t in trials]
    sys.exit(0 if results and all(results) else 1)


if __name__ == "__main__":
    main()
