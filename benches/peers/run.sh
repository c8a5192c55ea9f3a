#!/usr/bin/env bash
# Runs psg and the peer tools (rpgsolve, Issy, GenSys; built by build.sh) on the same
# games and prints a markdown table: per game and tool the median wall-clock time of
# N runs and the verdict, and the ratio psg / fastest peer.
#
# Usage: benches/peers/run.sh [-n N] [-t SECONDS] [-o OUT.md] [PEERS_DIR] [GAME-SUBSTRING...]
#   -n N        runs per tool and game (default 5; $RUNS)
#   -t SECONDS  limit per run, for psg (--timeout) and the peers (timeout(1)) (default 120; $LIMIT)
#   -o OUT.md   also write the table to OUT.md
#   PEERS_DIR   where build.sh put the tools (default $PEERS_DIR, else /tmp/psg-peers)
#   GAME-SUBSTRING  only the games whose psg file name contains one of them
# psg is $PSG, default target/release/psg of this checkout (build it first with
# cargo build --release). $PSG_ARGS is added to psg's command line (for instance
# "--engine symbolic"). Not run in CI.
#
# The peers read their own formats. Each psg model in examples/benchmarks/ is mapped
# below to the peer's file for the same game in the public benchmark repositories as
# build.sh cloned them under $PEERS_DIR/src (nothing is copied into the project).
# Where no public file exists for a peer, the cell is "n/a". Cinderella's .rpg files
# are the published ones (C = 1.4, 2.0, 2.5, 3.0) or, for the other C, the published
# C = 1.4 file with its capacity changed (see below). The peers are rpgsolve, Issy at
# v1.0-CAV25 and Issy at a60c900 (`issy-main`, the newest that builds here: build.sh).
set -u
RUNS=${RUNS:-5}
LIMIT=${LIMIT:-120}
OUT=
while getopts "n:t:o:" opt; do
  case $opt in
    n) RUNS=$OPTARG ;;
    t) LIMIT=$OPTARG ;;
    o) OUT=$OPTARG ;;
    *) sed -n '2,20p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -gt 0 ] && [ -d "$1" ]; then PEERS_DIR=$1; shift; fi
PEERS_DIR=${PEERS_DIR:-/tmp/psg-peers}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PSG=${PSG:-$ROOT/target/release/psg}
PSG_ARGS=${PSG_ARGS:-}
BENCH=$ROOT/examples/benchmarks
S=$PEERS_DIR/src
export PATH="$PEERS_DIR/bin:$PATH"   # the z3 4.15.4 the Haskell tools call

# psg file | expected | rpg file for rpgsolve and Issy | GenSys script and arguments
# (paths relative to $S; GenSys scripts relative to $S/gensys/benchmarks; "-": none;
# "~" before a GenSys script: GenSys's file is a variant of the game, not the same game
# (see README.md), so its cell shows its verdict as it is and it is left out of the ratio)
GAMES="
neider-box.psg|realizable|sweap/benchmarks/rpgsolve/neider-box.rpg|~dtsynth/box.py
neider-box-limited.psg|realizable|sweap/benchmarks/rpgsolve/neider-box-limited.rpg|~dtsynth/box_limited.py
neider-diagonal.psg|realizable|sweap/benchmarks/rpgsolve/neider-diagonal.rpg|~dtsynth/diagonal.py
neider-evasion.psg|realizable|sweap/benchmarks/rpgsolve/neider-evasion.rpg|~dtsynth/evasion.py
neider-follow.psg|realizable|sweap/benchmarks/rpgsolve/neider-follow.rpg|~dtsynth/follow.py
neider-solitary.psg|realizable|sweap/benchmarks/rpgsolve/neider-solitary.rpg|~dtsynth/box_solitary.py
neider-square-5x5.psg|realizable|sweap/benchmarks/rpgsolve/neider-square-5x5.rpg|~dtsynth/square.py
watertank.psg|realizable|isrs-benchmarks/rpg-format/bm22-watertank-double-safety.rpg|-
repair-lock.psg|realizable|-|repairLock.py
cinderella-1.4.psg|unrealizable|PUB:popl24-cinderella-14.rpg|cinderella.py 1.4 0
cinderella-1.5.psg|unrealizable|GEN:cinderella-1.5.rpg|cinderella.py 1.5 0
cinderella-1.6.psg|unrealizable|GEN:cinderella-1.6.rpg|cinderella.py 1.6 0
cinderella-1.8.psg|unrealizable|GEN:cinderella-1.8.rpg|cinderella.py 1.8 0
cinderella-1.9.psg|unrealizable|GEN:cinderella-1.9.rpg|cinderella.py 1.9 0
cinderella-2.0.psg|realizable|PUB:popl24-cinderella-20.rpg|cinderella.py 2.0 0
cinderella-2.5.psg|realizable|PUB:popl24-cinderella-25.rpg|cinderella.py 2.5 0
cinderella-3.0.psg|realizable|PUB:popl24-cinderella-30.rpg|cinderella.py 3.0 0
"

# Cinderella: the published files (phheim/infinite-state-reactive-synthesis-benchmarks,
# rpgs/popl24-cinderella-{14,20,25,30}.rpg, with BReal buckets; build.sh or README.md
# puts them in $PEERS_DIR/published) for C = 1.4, 2.0, 2.5, 3.0. For the other C no
# file is published: the published C = 1.4 file with only its capacity changed, written
# into $PEERS_DIR/gen, so every C is the peers' own encoding, never a weaker one.
PUB=$PEERS_DIR/published
mkdir -p "$PEERS_DIR/gen" "$PEERS_DIR/logs"
if [ -f "$PUB/popl24-cinderella-14.rpg" ]; then
  for c in 1.5 1.6 1.8 1.9; do
    sed "s/ 1\.4)/ $c)/g" "$PUB/popl24-cinderella-14.rpg" >"$PEERS_DIR/gen/cinderella-$c.rpg"
  done
fi

now() { date +%s.%N; }

# run_tool NAME DIR CMD...: RUNS runs; prints "MEDIAN VERDICT" (VERDICT: realizable,
# unrealizable, timeout, error); output of the last run in $PEERS_DIR/logs.
run_tool() {
  local tool=$1 dir=$2; shift 2
  local times=() verdict=error v s e out rc k
  out="$PEERS_DIR/logs/$GAME_ID.$tool.out"
  for ((k = 0; k < RUNS; k++)); do
    s=$(now)
    (cd "$dir" && timeout "$LIMIT" "$@") </dev/null >"$out" 2>"$out.err"
    rc=$?
    e=$(now)
    if [ $rc = 124 ]; then v=timeout
    else
      case $tool in
        psg) case $rc in 0) v=realizable ;; 10) v=unrealizable ;; 20) v=inconclusive ;; *) v=error ;; esac ;;
        gensys) if grep -q '^UNREALIZABLE' "$out"; then v=unrealizable
                elif grep -q '^REALIZABLE' "$out"; then v=realizable; else v=error; fi ;;
        *) case $(grep -m1 -E '^(Realizable|Unrealizable)$' "$out") in
             Realizable) v=realizable ;; Unrealizable) v=unrealizable ;; *) v=error ;; esac ;;
      esac
    fi
    verdict=$v
    times+=("$(echo "$e - $s" | bc)")
    # a run that found no answer is not repeated
    case $v in timeout|error|inconclusive) break ;; esac
  done
  printf '%s\n' "${times[@]}" | sort -g | awk '{a[NR]=$1} END {printf "%.2f", (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'
  echo " $verdict"
}

cell() { # cell MEDIAN VERDICT EXPECTED
  case $2 in
    "$3") echo "$1 s" ;;
    timeout) echo "no answer in ${LIMIT} s" ;;
    inconclusive) echo "inconclusive ($1 s)" ;;
    error) echo "error" ;;
    *) echo "WRONG: $2 ($1 s)" ;;
  esac
}

have() { [ -x "$PEERS_DIR/bin/$1" ]; }

{
echo "psg and its peers, median of $RUNS runs (wall clock, limit $LIMIT s per run), $(date -u +%Y-%m-%d) on $(nproc) cores, $(uname -m)"
echo "psg: $("$PSG" --version 2>/dev/null | head -1) $PSG_ARGS; z3 for the peers: $(z3 --version 2>/dev/null)"
echo
echo "| game | expected | psg | rpgsolve | Issy v1.0-CAV25 | Issy a60c900 | GenSys | psg / fastest peer |"
echo "|---|---|---|---|---|---|---|---|"
} | tee ${OUT:+"$OUT"}

echo "$GAMES" | while IFS='|' read -r file expected rpg gensys; do
  [ -n "$file" ] || continue
  if [ $# -gt 0 ]; then
    keep=0; for pat in "$@"; do case $file in *"$pat"*) keep=1 ;; esac; done
    [ $keep = 1 ] || continue
  fi
  GAME_ID=${file%.psg}
  read -r pt pv < <(run_tool psg "$ROOT" "$PSG" solve --timeout "$LIMIT" $PSG_ARGS "$BENCH/$file")
  cells=("$(cell "$pt" "$pv" "$expected")")
  best=
  case $rpg in GEN:*) rpgpath="$PEERS_DIR/gen/${rpg#GEN:}" ;; PUB:*) rpgpath="$PUB/${rpg#PUB:}" ;; -) rpgpath= ;; *) rpgpath="$S/$rpg" ;; esac
  for tool in rpgsolve issy issy-main gensys; do
    t= v=
    variant=0
    if [ $tool = gensys ]; then
      script=$gensys
      case $script in "~"*) variant=1; script=${script#"~"} ;; esac
      if [ "$script" != - ] && have gensys-run; then
        read -r t v < <(run_tool gensys "$S/gensys/benchmarks" gensys-run $script)
      fi
    elif [ -n "$rpgpath" ] && have $tool; then
      if [ $tool = rpgsolve ]; then
        read -r t v < <(run_tool rpgsolve "$PEERS_DIR" sh -c 'exec rpgsolve <"$1"' sh "$rpgpath")
      else
        read -r t v < <(run_tool $tool "$PEERS_DIR" $tool --rpg --quiet "$rpgpath")
      fi
    fi
    if [ -z "$t" ]; then
      if [ $tool = gensys ] || [ -z "$rpgpath" ]; then cells+=("n/a"); else cells+=("not built"); fi
      continue
    fi
    if [ $variant = 1 ]; then cells+=("($t s, $v; a variant)"); continue; fi
    cells+=("$(cell "$t" "$v" "$expected")")
    if [ "$v" = "$expected" ] && { [ -z "$best" ] || [ "$(echo "$t < $best" | bc)" = 1 ]; }; then best=$t; fi
  done
  if [ "$pv" = "$expected" ] && [ -n "$best" ]; then
    ratio=$(echo "scale=2; $pt / $best" | bc | sed 's/^\./0./')
  else ratio="-"; fi
  echo "| ${file%.psg} | $expected | ${cells[0]} | ${cells[1]} | ${cells[2]} | ${cells[3]} | ${cells[4]} | $ratio |" | tee -a ${OUT:+"$OUT"}
done
