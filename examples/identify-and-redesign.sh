#!/usr/bin/env bash
# The loop a user runs when the robot does not do what the book's model says:
#   run -> log -> identify -> design -> verify -> run, on the identified model.
#
# "The robot" here is the simulated robot with a plant the design does not know: Table 1 of the
# paper with an armature (the drive's rotor, Ia = 0.03 kg*m^2, 18 % of m22) and link 2's centre
# of mass 3 cm off its axis (examples/my-robot.yaml). On a real robot, `run --robot udp://...`
# replaces `--robot sim --model my-robot.yaml` and everything else stays.
#
# Usage: examples/identify-and-redesign.sh [BRACHIO] [WORKDIR]   (docs/identify.md walks through it)
# Exits non-zero, with a line saying which step, if an outcome is not the one described.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
brachio="${1:-$here/../build/brachio}"
work="${2:-$(mktemp -d)}"
mkdir -p "$work" && cd "$work"
robot="$here/my-robot.yaml"
fail() { echo "identify-and-redesign: $*" >&2; exit 1; }

# 1. The design on the book's model (Table 1), and the robot missing its first bar with it.
"$brachio" design ladder --spacing 0.6 --model table1 -o nominal.yaml
if "$brachio" run nominal.yaml --robot sim --model "$robot" --rungs 3 --seed 1 --log run.csv; then
  fail "step 1: the Table 1 design completed on the robot (expected a miss)"
fi

# 2. What the robot did, identified: the masses of link 2, its inertia, the armature and the
#    offset, from the one failed swing's log.
"$brachio" identify run.csv --model table1 --fit m2,lc2,I2,Ia,e2 -o identified.yaml

# 3. The ladder designed again on the identified model.
"$brachio" design ladder --spacing 0.6 --model identified.yaml -o redesigned.yaml

# 4. Verified on the identified model with the paper's uncertainty (masses +-5 %, elbow friction
#    +-30 %), through the runtime, and run on the robot.
"$brachio" verify redesigned.yaml --model identified.yaml --uncertainty "$here/../problems/uncertainty-paper.yaml" \
  --samples 40 -j 2
"$brachio" run redesigned.yaml --robot sim --model "$robot" --rungs 3 --seed 1 || fail "step 4: the redesign missed"
echo "identify-and-redesign: the redesign on the identified model completes 3 rungs where the Table 1 design missed"
