#!/bin/bash
# Writes the partial-information benchmark families of issue 26 into DIR (default
# benches/partial/out): Neider's box game with the robot's column hidden, width W
# (fused and phase-encoded);
# the phase-encoded Cinderella–Stepmother game, blind or with bucket 5 hidden; the
# phase-encoded follow game with the follower's own y0 hidden; and each of them again
# with system updates instead of the phase (the system's move sets the robot's
# position, empties the pair: docs/semantics.md, "System updates"). The argued verdicts
# are in the files kept in examples/benchmarks/partial/, of which these are the
# other sizes.
#
# usage: benches/partial/models.sh [DIR]
set -euo pipefail
dir=${1:-benches/partial/out}
mkdir -p "$dir"

box() {  # box WIDTH
  local w=$1 start=$(( ($1 - 1) / 2 ))
  cat <<EOT
// Neider's box game, width $w, the robot's column x hidden (see
// examples/benchmarks/partial/neider-box-hidden-x-9.psg for the argument).
// expect: unrealizable
game neider_box_hidden_x_$w

enum Step { stay, inc, dec }

const width = $w

input x: int
input y: int
output mx: Step
output my: Step

observe x never
observe y always

define dx = (if mx == inc then 1 else (if mx == dec then -1 else 0))
define dy = (if my == inc then 1 else (if my == dec then -1 else 0))

init x == $start && y == 0

environment {
  when true: x' - (x + dx) >= -1 && x' - (x + dx) <= 1 && y' - (y + dy) >= -1 && y' - (y + dy) <= 1
}

always not (x < 0 || x > width - 1)
always not (turn == environment && (x + dx < 0 || x + dx > width - 1))  // after the system's move
EOT
}

box_phase() {  # box_phase WIDTH: the same game in the phase encoding
  local w=$1 start=$(( ($1 - 1) / 2 ))
  cat <<EOT
// Neider's box game, width $w, the robot's column x hidden, in the phase encoding
// of the reactive-program-game files: the system's move and the environment's are
// separate steps, told apart by the input env_turn.
// expect: unrealizable
game neider_box_phase_hidden_x_$w

enum Step { stay, inc, dec }

const width = $w

input env_turn: bool
input x: int
input y: int
output mx: Step
output my: Step

observe env_turn always
observe x never
observe y always

define dx = (if mx == inc then 1 else (if mx == dec then -1 else 0))
define dy = (if my == inc then 1 else (if my == dec then -1 else 0))

init !env_turn && x == $start && y == 0

environment {
  when !env_turn: env_turn' && x' == x + dx && y' == y + dy
  when env_turn: !env_turn' && x' - x >= -1 && x' - x <= 1 && y' - y >= -1 && y' - y <= 1
}

always not (x < 0 || x > width - 1)
EOT
}

box_update() {  # box_update WIDTH: the same game with system updates, no phase
  local w=$1 start=$(( ($1 - 1) / 2 ))
  cat <<EOT
// Neider's box game, width $w, the robot's column x hidden, with system updates: the
// system's move sets the position (x' == x + dx), the environment's adds its step.
// expect: unrealizable
game neider_box_update_hidden_x_$w

enum Step { stay, inc, dec }

const width = $w

input x: int
input y: int
output mx: Step
output my: Step

observe x never
observe y always

define dx = (if mx == inc then 1 else (if mx == dec then -1 else 0))
define dy = (if my == inc then 1 else (if my == dec then -1 else 0))

init x == $start && y == 0

system {
  when true: x' == x + dx && y' == y + dy
}

environment {
  when true: x' - x >= -1 && x' - x <= 1 && y' - y >= -1 && y' - y <= 1
}

always not (x < 0 || x > width - 1)
EOT
}

cinderella_update() {  # cinderella_update C blind|c5: system updates, no phase
  local c=$1 mode=$2 expect
  if [ "$mode" = blind ]; then
    expect=$(awk -v c="$c" 'BEGIN { print (c + 0 >= 3 ? "realizable" : "unrealizable") }')
  else
    expect=realizable
  fi
  cat <<EOT
// The Cinderella–Stepmother game, C = $c, $mode, with system updates: Cinderella's
// move empties her pair (see examples/benchmarks/partial/cinderella-update-2.5-blind.psg).
// expect: $expect
game cinderella_update_$(echo "$c" | tr . _)_$mode

enum Pair { p12, p23, p34, p45, p51 }

const cap = $c

input b1: real
input b2: real
input b3: real
input b4: real
input b5: real
output u: Pair

EOT
  if [ "$mode" = blind ]; then
    for i in 1 2 3 4 5; do echo "observe b$i never"; done
  else
    for i in 1 2 3 4; do echo "observe b$i always"; done
    echo "observe b5 never"
  fi
  cat <<'EOT'

init b1 == 0 && b2 == 0 && b3 == 0 && b4 == 0 && b5 == 0

system {
  when u == p12: b1' == 0 && b2' == 0
  when u == p23: b2' == 0 && b3' == 0
  when u == p34: b3' == 0 && b4' == 0
  when u == p45: b4' == 0 && b5' == 0
  when u == p51: b5' == 0 && b1' == 0
}

environment {
  when true: b1' >= b1 && b2' >= b2 && b3' >= b3 && b4' >= b4 && b5' >= b5
             && (b1' - b1) + (b2' - b2) + (b3' - b3) + (b4' - b4) + (b5' - b5) <= 1
}

always not (b1 > cap || b2 > cap || b3 > cap || b4 > cap || b5 > cap)
EOT
}

cinderella() {  # cinderella C blind|c5
  local c=$1 mode=$2 expect
  if [ "$mode" = blind ]; then
    expect=$(awk -v c="$c" 'BEGIN { print (c + 0 >= 3 ? "realizable" : "unrealizable") }')
  else
    expect=realizable
  fi
  cat <<EOT
// The phase-encoded Cinderella–Stepmother game, C = $c, $mode (see
// examples/benchmarks/partial/cinderella-phase-2.5-blind.psg for the encoding and
// the argument).
// expect: $expect
game cinderella_phase_$(echo "$c" | tr . _)_$mode

enum Move { p12, p23, p34, p45, p51, wait }

const cap = $c

input pour: bool
input b1: real
input b2: real
input b3: real
input b4: real
input b5: real
output u: Move

observe pour always
EOT
  if [ "$mode" = blind ]; then
    for i in 1 2 3 4 5; do echo "observe b$i never"; done
  else
    for i in 1 2 3 4; do echo "observe b$i always"; done
    echo "observe b5 never"
  fi
  cat <<'EOT'

init !pour && b1 == 0 && b2 == 0 && b3 == 0 && b4 == 0 && b5 == 0

system {
  allow u == wait when pour
  allow u != wait when !pour
}

environment {
  when !pour && u == p12: b1' == 0 && b2' == 0 && pour'
  when !pour && u == p23: b2' == 0 && b3' == 0 && pour'
  when !pour && u == p34: b3' == 0 && b4' == 0 && pour'
  when !pour && u == p45: b4' == 0 && b5' == 0 && pour'
  when !pour && u == p51: b5' == 0 && b1' == 0 && pour'
  when pour: !pour'
             && b1' >= b1 && b2' >= b2 && b3' >= b3 && b4' >= b4 && b5' >= b5
             && (b1' - b1) + (b2' - b2) + (b3' - b3) + (b4' - b4) + (b5' - b5) <= 1
}

always not (b1 > cap || b2 > cap || b3 > cap || b4 > cap || b5 > cap)
EOT
}

for w in 3 5 7 9 11 13 15 17 19 21; do box "$w" > "$dir/box-hidden-x-$w.psg"; done
for w in 5 9 13 17 21; do box_phase "$w" > "$dir/box-phase-hidden-x-$w.psg"; done
for c in 2.0 2.2 2.5 2.8 3.0; do cinderella "$c" blind > "$dir/cinderella-phase-$c-blind.psg"; done
cinderella 2.5 c5 > "$dir/cinderella-phase-2.5-c5.psg"
cp examples/benchmarks/partial/neider-follow-phase-hidden-y0.psg "$dir/"
for w in 5 9 13 17 21; do box_update "$w" > "$dir/box-update-hidden-x-$w.psg"; done
for c in 2.0 2.2 2.5 2.8 3.0; do cinderella_update "$c" blind > "$dir/cinderella-update-$c-blind.psg"; done
cinderella_update 2.5 c5 > "$dir/cinderella-update-2.5-c5.psg"
cp examples/benchmarks/partial/neider-follow-update-hidden-y0.psg "$dir/"
