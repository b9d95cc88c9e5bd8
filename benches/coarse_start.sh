#!/bin/sh
# Coarse-mesh starts against the flat start (BENCHMARKS.md, "Coarse-mesh starts"): every shipped
# sample whose [simulation] solves the continuous design, and the 300 x 40 mm +-45 degree helix at
# 48 kPa (the cold-solve case), simulated with `start = "flat"` and `start = "coarse"` one after
# the other, ROUNDS times (default 2). Prints one line per solve: scene, start, round, dofs, the
# coarse levels' dofs and Newton iterations, the fine mesh's Newton iterations, the solve's wall
# time (report total, s), and the largest difference of any measure from the flat start's
# (relative to the measure, at least 1).
#
#   cargo build --release && sh benches/coarse_start.sh target/release/fspa
set -eu
FSPA=$(realpath "${1:?usage: coarse_start.sh FSPA_BINARY}")
ROUNDS=${ROUNDS:-2}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$ROOT"/samples/*.svg "$ROOT"/samples/*.csv "$WORK"/
cat > "$WORK/helix.toml" <<'TOML'
version = 1
name = "helix"
output = "out/helix"
[sheet]
length_mm = 300
width_mm = 40
seal_band_mm = 5
[orientation.top]
kind = "uniform"
angle_deg = 45
[orientation.bottom]
kind = "uniform"
angle_deg = -45
[pattern]
pitch_mm = 10
[fabrication]
targets = ["laser"]
[simulation]
pressures_kpa = [48]
boundary = "clamped-start"
TOML
scenes="$WORK/helix.toml"
for s in "$ROOT"/samples/*.toml; do
    if grep -q '^\[simulation\]' "$s" && ! grep -q '^design = "texture"' "$s"; then scenes="$scenes $s"; fi
done
for s in $scenes; do
    name=$(basename "$s" .toml)
    for round in $(seq "$ROUNDS"); do
        for start in flat coarse; do
            python3 - "$s" "$WORK/$name-$start.toml" "$start" <<'PY'
import sys
text = open(sys.argv[1]).read()
open(sys.argv[2], "w").write(text.replace("[simulation]\n", '[simulation]\nstart = "%s"\n' % sys.argv[3], 1))
PY
            (cd "$WORK" && "$FSPA" -q simulate "$name-$start.toml" --force --json --out "$WORK/out-$name-$start" > "$WORK/$name-$start.json")
            python3 - "$WORK" "$name" "$start" "$round" <<'PY'
import csv, json, sys
work, name, start, rnd = sys.argv[1:]
stage = json.load(open(f"{work}/{name}-{start}.json"))["stages"]["simulate"]
rows = lambda s: list(csv.DictReader(open(f"{work}/out-{name}-{s}/simulate/measures.csv")))
diff = 0.0
for a, b in zip(rows("flat"), rows(start)):
    for k, v in a.items():
        if v and b[k]:
            diff = max(diff, abs(float(v) - float(b[k])) / max(abs(float(v)), 1.0))
sv = stage["solver"]
print(f"{name} {start} round {rnd}: dofs {stage['dofs']} coarse {sv['coarse_dofs']} dofs / {sv['coarse_newton_iterations']} its, "
      f"fine {stage['newton_iterations']} its, {stage['seconds']['total']:.3f} s, measures differ by {diff:.1e}")
PY
        done
    done
done
