#!/bin/sh
# Peak memory of `fspa simulate` against the mesh: the measured model behind the simulation's
# cell limit (fem::limits). A 300 x 40 mm pillow, +45 / -45 degree stripe fields on the two faces
# (continuous design), start clamped, one pressure (2 kPa: the peak is the sparse factor's, which
# does not depend on the load), at each mesh size given (default 5 2.5 1.25 0.8 mm):
#
#   sh benches/memory.sh target/release/fspa [MESH_MM ...]
#
# Prints a Markdown table: mesh size, cells per face, dofs, peak resident set (GNU time's
# "Maximum resident set size"), bytes per cell, wall time.
set -eu
FSPA=$(realpath "${1:?usage: memory.sh FSPA_BINARY [MESH_MM ...]}")
shift
[ $# -gt 0 ] || set -- 5 2.5 1.25 0.8
[ -x /usr/bin/time ] || { echo "memory.sh needs GNU time (/usr/bin/time; Debian package time)" >&2; exit 1; }
DIR=$(mktemp -d)
trap 'rm -rf "$DIR"' EXIT
echo "| mesh mm | cells per face | dofs | peak RSS MiB | bytes per cell | s |"
echo "|---|---|---|---|---|---|"
for h in "$@"; do
    cat > "$DIR/m.toml" <<SCENE
version = 1
name = "memory"
output = "out"

[sheet]
length_mm = 300
width_mm = 40
seal_band_mm = 5

[sheet.valve]
end = "none"

[orientation.top]
kind = "stripes"
angle_deg = 45

[orientation.bottom]
kind = "stripes"
angle_deg = -45

[pattern]
pitch_mm = 10

[simulation]
mesh_size_mm = $h
boundary = "clamped-start"
pressures_kpa = [2]
SCENE
    /usr/bin/time -v "$FSPA" simulate "$DIR/m.toml" --force > "$DIR/log" 2>&1 || { cat "$DIR/log" >&2; exit 1; }
    kb=$(sed -n 's/.*Maximum resident set size (kbytes): //p' "$DIR/log")
    dofs=$(sed -n 's/.*simulate continuous field: \([0-9]*\) dofs.*/\1/p' "$DIR/log")
    secs=$(sed -n 's/.*dofs, computed in \([0-9.]*\) s.*/\1/p' "$DIR/log")
    awk -v h="$h" -v kb="$kb" -v d="$dofs" -v s="$secs" 'BEGIN {
        c = (300 / h) * (40 / h);
        printf "| %s | %.0f | %s | %.1f | %.0f | %s |\n", h, c, d, kb / 1024, kb * 1024 / c, s }'
done
