#!/bin/sh
# The twist of uniform +theta / -theta designs against the fibre angle, continuous against as cut
# (BENCHMARKS.md "The twist against the fibre angle: what a membrane law cannot see"). Each row
# is one `fspa simulate` (its 48 kPa row) of a pillow held at its start, Dyneema/TPU, 5 mm seal band,
# 10 mm pitch unless stated: the continuous field with the texture law or eq 7 (5 mm mesh), or
# the grown Turing texture or the exact stripes as cut (5 mm mesh refined to 1.25 mm at the
# patches' edges; at a 5 mm pitch 2.5 / 0.625 mm). Usage:
#   sh benches/twist_angle_sweep.sh target/release/fspa [DIR] [GROUP]
# GROUP: `sample` (300 x 40 mm with the samples' valve, Turing: law, eq 7, texture), `narrow`
# and `wide` (150 x 40 and 150 x 80 mm, no valve), `stripes` (150 x 40 mm exact stripes, eq 7
# and as cut), `pitch` (the stripes at a 5 mm pitch), `shell` (the stripes in the shell model),
# `pressure` (the stripes through 2 to 48 kPa, every row printed) or `all` (the default).
# Prints one CSV row per run: name, then the measures of simulate/measures.csv at 48 kPa.
F=${1:-target/release/fspa}
D=${2:-target/twist-angle-sweep}
G=${3:-all}
mkdir -p "$D"

# one NAME LENGTH WIDTH VALVE(start|none) KIND(uniform|stripes) THETA LAW(texture|rule-of-mixtures)
#     DESIGN(continuous|texture) PITCH MESH EDGE [MODEL] [PRESSURES]: at 48 kPa, or at 34, 48, 62 kPa (the samples'
#     pressures, so the load path is theirs) with the valve
one() {
  if [ "$4" = "start" ]; then P="[34, 48, 62]"; else P="[48]"; fi
  P=${13:-$P}
  if [ "$4" = "start" ]; then V='end = "start"
length_mm = 12
width_mm = 10'; else V='end = "none"'; fi
  if [ "$8" = "texture" ]; then X="design = \"texture\"
texture_edge_mm = ${11}"; else X=""; fi
  if [ "$5" = "stripes" ]; then S="pitch_mm = $9"; else S=""; fi
  cat > "$D/$1.toml" <<EOT
version = 1
name = "$1"
output = "out-$1"
[sheet]
length_mm = $2
width_mm = $3
seal_band_mm = 5
[sheet.valve]
$V
[materials]
preset = "dyneema-tpu"
micromechanics = "$7"
[orientation.top]
kind = "$5"
angle_deg = $6
$S
[orientation.bottom]
kind = "$5"
angle_deg = -$6
$S
[pattern]
pitch_mm = $9
[simulation]
model = "${12:-fabric}"
mesh_size_mm = ${10}
$X
boundary = "clamped-start"
pressures_kpa = $P
EOT
  "$F" -q simulate "$D/$1.toml" || exit 1
  echo "$1,$(grep '^48,' "$D/out-$1/simulate/measures.csv")"
}

if [ "$G" = all ] || [ "$G" = sample ]; then
  for t in 30 45 60 75; do
    one "sample-t$t-law" 300 40 start uniform $t texture continuous 10 5 -
    one "sample-t$t-eq7" 300 40 start uniform $t rule-of-mixtures continuous 10 5 -
    one "sample-t$t-turing" 300 40 start uniform $t rule-of-mixtures texture 10 5 1.25
  done
fi
if [ "$G" = all ] || [ "$G" = narrow ]; then
  for t in 30 45 60 75; do
    one "narrow-t$t-law" 150 40 none uniform $t texture continuous 10 5 -
    one "narrow-t$t-turing" 150 40 none uniform $t rule-of-mixtures texture 10 5 1.25
  done
fi
if [ "$G" = all ] || [ "$G" = wide ]; then
  for t in 45 60; do
    one "wide-t$t-law" 150 80 none uniform $t texture continuous 10 5 -
    one "wide-t$t-turing" 150 80 none uniform $t rule-of-mixtures texture 10 5 1.25
  done
fi
if [ "$G" = all ] || [ "$G" = stripes ]; then
  for t in 30 45 60 75; do
    one "stripes-t$t-eq7" 150 40 none stripes $t rule-of-mixtures continuous 10 5 -
    one "stripes-t$t-cut" 150 40 none stripes $t rule-of-mixtures texture 10 5 1.25
  done
fi
if [ "$G" = all ] || [ "$G" = pitch ]; then
  # +-45 degree stripes on 80 x 40 mm at pitch / 2 refined to pitch / 8, at a 10 and a 5 mm pitch
  one "pitch-short-eq7" 80 40 none stripes 45 rule-of-mixtures continuous 10 5 -
  one "pitch-short-p10" 80 40 none stripes 45 rule-of-mixtures texture 10 5 1.25
  one "pitch-short-p5" 80 40 none stripes 45 rule-of-mixtures texture 5 2.5 0.625
  # 150 x 40 mm at a 5 mm pitch, 2.5 mm refined to 1.25 (two triangles across a gap)
  for t in 45 60; do
    one "pitch5-t$t-cut" 150 40 none stripes $t rule-of-mixtures texture 5 2.5 1.25
  done
fi
if [ "$G" = all ] || [ "$G" = shell ]; then
  # the same +-45 degree stripes in `model = "shell"`
  one "shell-eq7" 150 40 none stripes 45 rule-of-mixtures continuous 10 5 - shell
  one "shell-p10" 150 40 none stripes 45 rule-of-mixtures texture 10 5 1.25 shell
  one "shell-p5" 150 40 none stripes 45 rule-of-mixtures texture 5 2.5 1.25 shell
fi
if [ "$G" = all ] || [ "$G" = pressure ]; then
  for d in continuous texture; do
    one "pressure-$d" 150 40 none stripes 45 rule-of-mixtures $d 10 5 1.25 fabric "[2, 5, 10, 20, 48]"
    sed 1d "$D/out-pressure-$d/simulate/measures.csv" | sed "s/^/pressure-$d,/"
  done
fi
