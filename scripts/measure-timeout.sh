#!/usr/bin/env bash
# How far past --timeout psg solve runs: every example and a few hostile models, with
# each limit in LIMITS (seconds), printing the wall-clock time, the overshoot and the
# peak resident memory. Uses the release build. Usage:
#   bash scripts/measure-timeout.sh [LIMITS...]     (default: 1 3 10)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
psg=target/release/psg
limits=("${@:-1 3 10}")
limits=(${limits[@]})
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
# A 10^5-atom spec (predicates from every atom) and a 1,000-value enum input read by
# nothing: the cases of issue 13.
python3 - "$scratch" <<'PY'
import sys
d = sys.argv[1]
head = ("game g\nenum M { a, b }\ninput x: int\noutput u: M\nobserve x always\ninit x == 0 && u == a\n"
        "environment {\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}\n")
open(f"{d}/chain.psg", "w").write(head + "always not " + " && ".join(f"x >= {k}" for k in range(100000)) + "\n")
values = ", ".join(f"v{k}" for k in range(1000))
open(f"{d}/noise.psg", "w").write(head.replace("input x: int\n", f"input x: int\nenum Noise {{ {values} }}\ninput w: Noise\nobserve w always\n")
                                  + "always not x >= 3 || x <= -3\n")
PY
printf '%-40s %6s %8s %9s %8s\n' model limit seconds overshoot peak_MB
for limit in "${limits[@]}"; do
  for model in examples/*.psg examples/*/*.psg "$scratch"/chain.psg "$scratch"/noise.psg; do
    start=$(date +%s.%N)
    /usr/bin/time -f '%M' -o "$scratch/mem" "$psg" solve --timeout "$limit" "$model" >/dev/null 2>&1 || true
    end=$(date +%s.%N)
    seconds=$(echo "$end - $start" | bc)
    over=$(echo "$seconds - $limit" | bc)
    peak=$(( $(tail -1 "$scratch/mem") / 1024 ))
    printf '%-40s %6s %8.2f %9.2f %8s\n' "$(basename "$model")" "$limit" "$seconds" "$over" "$peak"
  done
done
