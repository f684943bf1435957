#!/usr/bin/env bash
# First README command: install what is missing, build, run the main job.
# Until `myolive serve --demo` exists this runs the most complete job there is: a virtual-lab
# gait take (unlabeled points, occlusions, ghosts) through the real-time pipeline.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
bash deploy/build.sh
out=build/demo
build/bin/myolive synth --motion gait --duration 20 --seed 1 --unlabeled --ghosts 3 \
  --occlusion 0.05 --out "$out"
build/bin/myolive process --markers "$out/markers.trc" --forces "$out/forces.mot" --unlabeled \
  --mass 70 --out "$out/result"
cat "$out/result/summary.json"
echo "demo: results in $out/result (kinematics.mot, torques.sto, grf.sto, summary.json)"
