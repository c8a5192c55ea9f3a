#!/usr/bin/env bash
# Encoding robustness: every examples/benchmarks/X-phase.psg and X-update.psg next to
# its fused X.psg (the same game: the phase encoding separates the system's move and
# the environment's by a Boolean phase input, as reactive-program-game files do; the
# update encoding moves by system updates). Prints a markdown table of CPU seconds
# (user + system: these 2-core machines are noisy, and psg's helper thread makes wall
# time depend on the other load), the median of N interleaved runs, and each
# encoding's ratio to the fused one. The target is a ratio of at most 1.3.
#
# Usage: benches/encodings.sh [-n N] (default 3; $RUNS). psg is $PSG, default
# target/release/psg (cargo build --release first). Not run in CI.
set -u
RUNS=${RUNS:-3}
while getopts "n:" opt; do
  case $opt in n) RUNS=$OPTARG ;; *) sed -n '2,11p' "$0" >&2; exit 2 ;; esac
done
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PSG=${PSG:-$ROOT/target/release/psg}
[ -x "$PSG" ] || { echo "no psg at $PSG: cargo build --release" >&2; exit 2; }
B=$ROOT/examples/benchmarks
cpu() { /usr/bin/time -f "%U %S" "$PSG" solve --no-dead-end-search "$1" 2>&1 >/dev/null | tail -1 | awk '{printf "%.2f", $1 + $2}'; }
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR] = $1} END {print (NR % 2 ? a[(NR + 1) / 2] : (a[NR / 2] + a[NR / 2 + 1]) / 2)}'; }
echo "CPU seconds, median of $RUNS interleaved runs, $(date -u +%Y-%m-%d), $(nproc) cores"
echo
echo "| game | fused | phase | phase / fused | update | update / fused |"
echo "|---|---|---|---|---|---|"
worst=0
for fused in "$B"/*.psg; do
  game=$(basename "$fused" .psg)
  case $game in *-phase|*-update) continue ;; esac
  variants=()
  for encoding in phase update; do [ -f "$B/$game-$encoding.psg" ] && variants+=("$encoding"); done
  [ ${#variants[@]} -gt 0 ] || continue
  declare -A times=([fused]="")
  for encoding in "${variants[@]}"; do times[$encoding]=""; done
  for ((k = 0; k < RUNS; k++)); do
    times[fused]+=" $(cpu "$fused")"
    for encoding in "${variants[@]}"; do times[$encoding]+=" $(cpu "$B/$game-$encoding.psg")"; done
  done
  base=$(median ${times[fused]})
  row="| $game | $base"
  for encoding in phase update; do
    if [ -n "${times[$encoding]+set}" ]; then
      t=$(median ${times[$encoding]})
      ratio=$(awk -v t="$t" -v b="$base" 'BEGIN {printf "%.2f", t / b}')
      worst=$(awk -v r="$ratio" -v w="$worst" 'BEGIN {print (r > w ? r : w)}')
      row+=" | $t | $ratio"
    else
      row+=" | - | -"
    fi
  done
  echo "$row |"
  unset times
done
echo
echo "largest ratio: $worst (target: at most 1.3)"
