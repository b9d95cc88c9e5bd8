#!/bin/sh
# The measurements behind the texture law's fibre efficiency (BENCHMARKS.md "The fibre
# efficiency: the texture law calibrated on the scene's own pillows"). Usage:
#   sh benches/fibre_efficiency.sh target/release/fspa [DIR] [GROUP]
# GROUP: `phase` (+-45 degree stripes as cut on a 150 x 40 mm pillow, the bottom face's stripes
# shifted by 0 / 2.5 / 5 / 7.5 mm), `modulus` (the continuous pillow with eq 7 and a softer fibre,
# 150 x 40 mm at 45 and 60 degrees, then the matching moduli on the 300 x 40 mm sample pillow),
# `strain` (the stripes' and the gaps' strains, needs python3 with meshio), `calibration` (the
# calibrated law of the samples' chamber and the 300 mm pillow at +-45 degrees with it) or `all`.
# Prints one line per run: name, then the measures at the last pressure (simulate/measures.csv).
F=${1:-target/release/fspa}
D=${2:-target/fibre-efficiency}
G=${3:-all}
mkdir -p "$D"
HERE=$(dirname "$0")

# scene NAME LENGTH VALVE(start|none) TOP BOTTOM MATERIALS-LINES DESIGN-LINES PRESSURES [EXTRA]
scene() {
  if [ "$3" = "start" ]; then V='end = "start"
length_mm = 12
width_mm = 10'; else V='end = "none"'; fi
  cat > "$D/$1.toml" <<EOT
version = 1
name = "$1"
output = "out-$1"
[sheet]
length_mm = $2
width_mm = 40
seal_band_mm = 5
[sheet.valve]
$V
[materials]
preset = "dyneema-tpu"
$6
[orientation.top]
$4
[orientation.bottom]
$5
[pattern]
pitch_mm = 10
[simulation]
model = "fabric"
mesh_size_mm = 5
$7
boundary = "clamped-start"
pressures_kpa = $8
$9
EOT
  "$F" -q simulate "$D/$1.toml" || exit 1
  echo "$1,$(tail -1 "$D/out-$1/simulate/measures.csv")"
}
TEX='design = "texture"
texture_edge_mm = 1.25'
stripes() { printf 'kind = "stripes"\nangle_deg = %s\npitch_mm = 10\nphase_mm = %s' "$1" "$2"; }
uniform() { printf 'kind = "uniform"\nangle_deg = %s' "$1"; }
soft_fibre() { printf 'micromechanics = "rule-of-mixtures"\n[materials.stiff]\nname = "Dyneema"\nyoungs_modulus_mpa = %s\nthickness_mm = 0.25' "$1"; }

if [ "$G" = all ] || [ "$G" = phase ]; then
  for ph in 0 2.5 5 7.5; do
    scene "phase-$ph" 150 none "$(stripes 45 0)" "$(stripes -45 $ph)" "" "$TEX" "[48]"
  done
fi
if [ "$G" = all ] || [ "$G" = modulus ]; then
  for t in 45 60; do
    for e in 8000 2000 500 250 150 100 60 30; do
      scene "modulus-t$t-e$e" 150 none "$(uniform $t)" "$(uniform -$t)" "$(soft_fibre $e)" "" "[48]"
    done
  done
  scene "sample-t45-e76.5" 300 start "$(uniform 45)" "$(uniform -45)" "$(soft_fibre 76.5)" "" "[34, 48, 62]"
  scene "sample-t60-e55" 300 start "$(uniform 60)" "$(uniform -60)" "$(soft_fibre 55)" "" "[34, 48, 62]"
fi
if [ "$G" = all ] || [ "$G" = strain ]; then
  scene "strain-texture" 150 none "$(stripes 45 0)" "$(stripes -45 0)" "" "$TEX" "[48]"
  scene "strain-continuous" 150 none "$(uniform 45)" "$(uniform -45)" "micromechanics = \"rule-of-mixtures\"" "" "[48]"
  for c in texture continuous; do
    python3 "$HERE/strain_partition.py" "$D/out-strain-$c/simulate/shape-48kPa.vtk" 45
  done
fi
if [ "$G" = all ] || [ "$G" = calibration ]; then
  scene "calibrated-t45" 300 start "$(uniform 45)" "$(uniform -45)" 'micromechanics = "texture"' "" "[34, 48, 62]" \
    '[homogenise.calibration]'
  cat "$D/out-calibrated-t45/homogenise/calibration.csv"
fi
