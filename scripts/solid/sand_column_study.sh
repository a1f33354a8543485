#!/usr/bin/env bash
# Sand column collapse study (issue 5, the paper's Fig. 7; Lube et al. 2004 scaling laws):
# runs the 3D axisymmetric columns of inputs/13_sand_column_3d at the deck resolution
# (r0/dx = 20: ~50k particles for a = 0.9, ~104k for a = 2.0, the paper's counts) for the
# friction angles 20, 30, 40 degrees, with and without tension cracking, then prints the
# normalised runout (r_inf - r0)/r0 against 1.24 a (a < 1.7) / 1.6 a^(1/2), the centre height
# and the time per step of every run (scripts/solid/column_analysis.py).
#
# Usage: scripts/solid/sand_column_study.sh [--coarse] [AMALGAM_EXE] [OUT_DIR] [extra --set ...]
#   --coarse: the resolution of the ctest gates (r0/dx = 10 for a = 0.9, 8 for a = 2.0, with
#   the floors and domains of tests/validation/test_solid_validation.cpp): ~6k and ~13k
#   particles, minutes per run on one core.
#   AMALGAM_EXE defaults to build/amalgam, OUT_DIR to output/sand_column_study.
#   Example (coarse, quick): scripts/solid/sand_column_study.sh build/amalgam out --set sph.dx=0.01 ...
#   MPI: AMALGAM_LAUNCH="mpirun -np 4" scripts/solid/sand_column_study.sh
# The coarse versions that gate the runout are in tests/validation/test_solid_validation.cpp
# ([solid][column], r0/dx = 10 and 8, a few minutes on two cores).
set -euo pipefail
coarse=0
if [[ "${1:-}" == --coarse ]]; then coarse=1; shift; fi
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
exe="${1:-$root/build/amalgam}"
out="${2:-$root/output/sand_column_study}"
shift $(( $# > 2 ? 2 : $# )) || true
launch="${AMALGAM_LAUNCH:-}"
mkdir -p "$out"
summary="$out/summary.txt"
: > "$summary"
coarse_args() { # the ctest gates' resolution, floor and domain for column a$1
  if [[ "$coarse" != 1 ]]; then return; fi
  if [[ "$1" == 09 ]]; then
    printf '%s\n' --set sph.dx=0.01 --set "domain.lower=[-0.38, -0.04, -0.38]" --set "domain.upper=[0.38, 0.12, 0.38]" \
      --set "bodies[1].shape={union: [{cylinder: {center: [0, -0.03, 0], radius: 0.36, length: 0.03, axis: y}}, {difference: [{cylinder: {center: [0, 0, 0], radius: 0.36, length: 0.03, axis: y}}, {cylinder: {center: [0, 0, 0], radius: 0.33, length: 0.03, axis: y}}]}]}"
  else
    printf '%s\n' --set sph.dx=0.0125 --set "domain.lower=[-0.475, -0.05, -0.475]" --set "domain.upper=[0.475, 0.23, 0.475]" \
      --set "bodies[1].shape={union: [{cylinder: {center: [0, -0.0375, 0], radius: 0.4575, length: 0.0375, axis: y}}, {difference: [{cylinder: {center: [0, 0, 0], radius: 0.4575, length: 0.0375, axis: y}}, {cylinder: {center: [0, 0, 0], radius: 0.42, length: 0.0375, axis: y}}]}]}"
  fi
}
for a in 09 20; do
  mapfile -t extra < <(coarse_args "$a")
  for variant in "" _no_tension_cracking; do
    for phi in 20 30 40; do
      # without tension cracking only the paper's phi = 30 (Fig. 7e)
      if [[ -n "$variant" && "$phi" != 30 ]]; then continue; fi
      name="a${a}${variant}_phi${phi}"
      deck="$root/inputs/13_sand_column_3d/sand_column_a${a}${variant}.yaml"
      echo "== $name" | tee -a "$summary"
      $launch "$exe" "$deck" --set materials.sand.solid.friction_angle=$phi \
          --set output.dir="$out/$name" --set time.output_interval=0.05 "${extra[@]}" "$@" > "$out/$name.log" 2>&1 || \
          echo "   (run stopped early: see $out/$name.log)" | tee -a "$summary"
      grep -E "^amalgam: (done|parallel|time split)" "$out/$name.log" | tee -a "$summary" || true
      python3 "$here/column_analysis.py" "$out/$name" | tail -1 | tee -a "$summary"
    done
  done
done
echo "summary: $summary"
