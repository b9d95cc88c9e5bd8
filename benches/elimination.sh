#!/bin/sh
# Nonlinear elimination against the plain Newton on textured pillows (BENCHMARKS.md, "Nonlinear
# elimination"): each case simulated with `solver = "no-elimination"` and then `"default"`, one
# after the other. Prints one line per solve: case, solver, dofs, Newton iterations, local solves
# and their Newton iterations, wall time (report total, s; the local solves' share), and the
# largest difference of any measure from the plain solver's (relative to the measure, at least 1).
# CASES picks a subset by name (default: all).
#
#   cargo build --release && sh benches/elimination.sh target/release/fspa
set -eu
FSPA=$(realpath "${1:?usage: elimination.sh FSPA_BINARY}")
CASES=${CASES:-"small ts-10 ts-5 ts-2.5 twist-5 cbend-5"}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
cp "$ROOT"/samples/*.svg "$ROOT"/samples/*.csv "$ROOT"/samples/*.toml "$WORK"/
# case: name, sample, mesh mm, edge mm, pressures
spec() {
    case "$1" in
    small) echo "twist-stripes-small 4 1 [20, 30]" ;;
    ts-10) echo "twist-stripes 10 2.5 [34]" ;;
    ts-5) echo "twist-stripes 5 1.25 [34]" ;;
    ts-2.5) echo "twist-stripes 2.5 0.625 [34]" ;;
    twist-5) echo "twist 5 1.25 [34, 48, 62]" ;;
    cbend-5) echo "c-bend-stripes 5 1.25 [27, 41, 55]" ;;
    esac
}
for c in $CASES; do
    set -- $(spec "$c")
    sample=$1 mesh=$2 edge=$3
    shift 3
    pressures="$*"
    for solver in no-elimination default; do
        python3 - "$WORK/$sample.toml" "$WORK/$c-$solver.toml" "$solver" "$mesh" "$edge" "$pressures" "$c" <<'PY'
import re, sys
src, dst, solver, mesh, edge, pressures, case = sys.argv[1:]
text = open(src).read()
text = re.sub(r'(?m)^output = .*$', f'output = "out-{case}"', text, count=1)
sim = text.index("[simulation]\n")
end = text.find("\n[", sim + 1)
end = len(text) if end < 0 else end + 1
body = "".join(l + "\n" for l in text[sim:end].splitlines()[1:]
               if not re.match(r"(mesh_size_mm|pressures_kpa|design|texture_edge_mm|solver) *=", l))
text = (text[:sim] + "[simulation]\n" + f'solver = "{solver}"\ndesign = "texture"\nmesh_size_mm = {mesh}\n'
        + f"texture_edge_mm = {edge}\npressures_kpa = {pressures}\n" + body + text[end:])
open(dst, "w").write(text)
PY
        (cd "$WORK" && "$FSPA" -q simulate "$c-$solver.toml" --force --json --out "$WORK/out-$c-$solver" > "$WORK/$c-$solver.json")
        python3 - "$WORK" "$c" "$solver" <<'PY'
import csv, json, sys
work, case, solver = sys.argv[1:]
stage = json.load(open(f"{work}/{case}-{solver}.json"))["stages"]["simulate"]
rows = lambda s: list(csv.DictReader(open(f"{work}/out-{case}-{s}/simulate/measures.csv")))
diff = 0.0
for a, b in zip(rows("no-elimination"), rows(solver)):
    for k, v in a.items():
        if v and b[k]:
            diff = max(diff, abs(float(v) - float(b[k])) / max(abs(float(v)), 1.0))
sv, t = stage["solver"], stage["seconds"]
print(f"{case} {solver}: dofs {stage['dofs']}, {stage['newton_iterations']} its, {sv['local_solves']} local solves / "
      f"{sv['local_newton_iterations']} its, {t['total']:.1f} s (local {t['local']:.1f} s), measures differ by {diff:.1e}", flush=True)
PY
    done
done
