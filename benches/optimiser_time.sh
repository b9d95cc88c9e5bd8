#!/bin/sh
# The optimiser's time per sample with several builds, one after the other per sample and round
# (BENCHMARKS.md, "The optimiser's forward solves"). Prints one line per run: sample, build, wall
# seconds, the optimisation stage's own seconds (report.json: the wall also holds the texture
# law and its calibration where the scene asks for them), CPU seconds (GNU time), peak resident
# set, the Newton iterations of the accepted designs' forward solves (optimise/history.csv), the
# final objective and the measure the sample designs.
# SAMPLES and ROUNDS choose the cases (default: the five optimised samples, one round).
#
#   sh benches/optimiser_time.sh OLD_FSPA NEW_FSPA [MORE_FSPA...]
set -eu
[ $# -ge 1 ] || { echo "usage: optimiser_time.sh FSPA_BINARY [FSPA_BINARY...]" >&2; exit 2; }
SAMPLES=${SAMPLES:-"c-bend s-bend twist finger trefoil"}
ROUNDS=${ROUNDS:-1}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$ROOT"/samples/*.svg "$ROOT"/samples/*.csv "$ROOT"/samples/*.toml "$WORK"/
r=1
while [ "$r" -le "$ROUNDS" ]; do
    for s in $SAMPLES; do
        for bin in "$@"; do
            tag=$(basename "$bin")
            out="$WORK/out-$s-$tag"
            (cd "$WORK" && /usr/bin/time -f "%e %U %S %M" -o "$out.time" "$bin" -q optimise "$s.toml" --force --out "$out")
            python3 - "$out" "$s" "$tag" "$r" <<'PY'
import csv, json, sys
out, sample, tag, rnd = sys.argv[1:]
wall, user, sys_, rss = open(out + ".time").read().split()
o = json.load(open(out + "/optimise/optimisation.json"))
its = sum(int(h["newton_iterations"]) for h in csv.DictReader(open(out + "/optimise/history.csv")))
m = o["measures"][-1]
# the optimisation's own seconds (the wall also holds the texture law and its calibration)
stage = json.load(open(out + "/report.json"))["stages"]["optimise"]["provenance"]
secs = stage.get("computed", {}).get("seconds", float("nan"))
measure = {"twist": "twist_deg"}.get(o["objective"], "bend_angle_deg")
if sample == "s-bend":
    measure = "inflection_angle_deg"
print(f"round {rnd} {sample} {tag}: wall {float(wall):.2f} s, optimiser {secs:.2f} s, CPU {float(user) + float(sys_):.2f} s, peak {int(rss) / 1024:.0f} MB, "
      f"accepted designs' Newton its {its}, iterations {o['report']['iterations']}, J {o['report']['final_objective']:.6e}, "
      f"{measure} {m[measure]:.3f}", flush=True)
PY
        done
    done
    r=$((r + 1))
done
