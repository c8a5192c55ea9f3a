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
# Where no public file exists for a peer, the cell is "n/a", except Cinderella for
# rpgsolve and Issy: its .rpg is written by this script into $PEERS_DIR/gen (our own
# translation, see cinderella_rpg below).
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
cinderella-1.4.psg|unrealizable|GEN:cinderella-1.4.rpg|cinderella.py 1.4 0
cinderella-1.5.psg|unrealizable|GEN:cinderella-1.5.rpg|cinderella.py 1.5 0
cinderella-1.6.psg|unrealizable|GEN:cinderella-1.6.rpg|cinderella.py 1.6 0
cinderella-1.8.psg|unrealizable|GEN:cinderella-1.8.rpg|cinderella.py 1.8 0
cinderella-1.9.psg|unrealizable|GEN:cinderella-1.9.rpg|cinderella.py 1.9 0
cinderella-2.0.psg|realizable|GEN:cinderella-2.0.rpg|cinderella.py 2.0 0
cinderella-2.5.psg|realizable|GEN:cinderella-2.5.rpg|cinderella.py 2.5 0
cinderella-3.0.psg|realizable|GEN:cinderella-3.0.rpg|cinderella.py 3.0 0
"

# Our reactive-program-game translation of examples/benchmarks/cinderella-C.psg (no
# public .rpg of the real-valued game exists): the stepmother's pour is the inputs
# p1..p5 (an invalid pour, a negative amount or more than 1 in all, sends the game to
# a safe sink: the environment loses), then the bucket check, then Cinderella's
# choice of pair. As in GenSys's cinderella.py and psg's model, the buckets start empty.
cinderella_rpg() {
  local c=$1 i
  echo "type Safety"; echo
  for i in 1 2 3 4 5; do echo "input p$i Real"; done; echo
  for i in 1 2 3 4 5; do echo "output b$i Real"; done; echo
  echo "loc init 1"; echo "loc pour 1"; echo "loc empty 1"; echo "loc overflow 0"; echo "loc cheat 1"; echo
  echo "init init"; echo
  echo "trans init"
  echo "    sys (((b1 0.0) (b2 0.0) (b3 0.0) (b4 0.0) (b5 0.0)) pour)"; echo
  echo "trans pour"
  echo "    if (or (< p1 0.0) (< p2 0.0) (< p3 0.0) (< p4 0.0) (< p5 0.0) (> (+ p1 (+ p2 (+ p3 (+ p4 p5)))) 1.0)) then cheat else"
  echo "    sys (((b1 (+ b1 p1)) (b2 (+ b2 p2)) (b3 (+ b3 p3)) (b4 (+ b4 p4)) (b5 (+ b5 p5))) empty)"; echo
  echo "trans empty"
  echo "    if (or (> b1 $c) (> b2 $c) (> b3 $c) (> b4 $c) (> b5 $c)) then overflow else"
  echo "    sys ("
  echo "        ((b1 0.0) (b2 0.0)) pour"
  echo "        ((b2 0.0) (b3 0.0)) pour"
  echo "        ((b3 0.0) (b4 0.0)) pour"
  echo "        ((b4 0.0) (b5 0.0)) pour"
  echo "        ((b5 0.0) (b1 0.0)) pour"
  echo "    )"; echo
  echo "trans overflow overflow"
  echo "trans cheat cheat"
}

mkdir -p "$PEERS_DIR/gen" "$PEERS_DIR/logs"
for c in 1.4 1.5 1.6 1.8 1.9 2.0 2.5 3.0; do cinderella_rpg $c >"$PEERS_DIR/gen/cinderella-$c.rpg"; done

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
echo "| game | expected | psg | rpgsolve | Issy | GenSys | psg / fastest peer |"
echo "|---|---|---|---|---|---|---|"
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
  case $rpg in GEN:*) rpgpath="$PEERS_DIR/gen/${rpg#GEN:}" ;; -) rpgpath= ;; *) rpgpath="$S/$rpg" ;; esac
  for tool in rpgsolve issy gensys; do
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
        read -r t v < <(run_tool issy "$PEERS_DIR" issy --rpg --quiet "$rpgpath")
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
  echo "| ${file%.psg} | $expected | ${cells[0]} | ${cells[1]} | ${cells[2]} | ${cells[3]} | $ratio |" | tee -a ${OUT:+"$OUT"}
done
