#!/bin/sh
# The texture law against textured pillows (BENCHMARKS.md "The texture law against textured
# pillows"): for uniform fields 0/0, 90/90 and +45/-45 at strengths 1 and 0.5 on a 120 x 40 mm
# pillow, the continuous design with the texture law and with eq 7 (5 mm mesh), and the grown
# texture (5 mm mesh refined to 2 mm at the patches' edges). Usage:
#   sh benches/texture_law_check.sh target/release/fspa [DIR]
# prints one CSV row per run: case, model, the first pressure's measures.
F=${1:-target/release/fspa}
D=${2:-target/texture-law-check}
mkdir -p "$D"
for case in "45 -45 1" "0 0 1" "90 90 1" "45 -45 0.5" "0 0 0.5" "90 90 0.5"; do
  set -- $case
  name="a$1_$2_s$3"
  if [ "$1" = "45" ]; then P="[34]"; else P="[27]"; fi
  for law in texture rule-of-mixtures tex; do
    if [ "$law" = "tex" ]; then M="rule-of-mixtures"; X='design = "texture"
texture_edge_mm = 2'; else M=$law; X=""; fi
    cat > "$D/$name-$law.toml" <<EOT
version = 1
name = "$name-$law"
output = "out-$name-$law"
[sheet]
length_mm = 120
width_mm = 40
seal_band_mm = 4
[sheet.valve]
end = "none"
[materials]
micromechanics = "$M"
[orientation.top]
kind = "uniform"
angle_deg = $1
strength = $3
[orientation.bottom]
kind = "uniform"
angle_deg = $2
strength = $3
[pattern]
pitch_mm = 8
[simulation]
mesh_size_mm = 5
$X
boundary = "clamped-start"
pressures_kpa = $P
EOT
    "$F" -q simulate "$D/$name-$law.toml" || exit 1
    echo "$name,$law,$(sed -n 2p "$D/out-$name-$law/simulate/measures.csv")"
  done
done
