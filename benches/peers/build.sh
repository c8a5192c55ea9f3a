#!/usr/bin/env bash
# Builds the peer tools psg is compared with, OUTSIDE the project:
#   rpgsolve  (phheim/rpgsolve, Haskell)
#   Issy      (phheim/issy, tag v1.0-CAV25, Haskell, with its three extra-deps
#              phheim/hanoi, phheim/finite, phheim/tsltools at the commits its
#              stack.yaml pins)
#   GenSys    (stanlysamuel/gensys, Python + z3)
# and clones the public benchmark repositories the peers read their inputs from
#   shaunazzopardi/sweap, phheim/infinite-state-reactive-synthesis-benchmarks.
#
# Usage: benches/peers/build.sh [PEERS_DIR]      (default $PEERS_DIR, else /tmp/psg-peers)
#
# Where the sources come from (first that applies, per repository owner/name):
#   $PEERS_GIT_BASE/owner/name          if PEERS_GIT_BASE is set (a git hosting base URL)
#   $PEERS_MIRROR/owner+name/repo       a local (bare) mirror, default /work/.mirror
# Needs: git, ghc (Debian: apt-get install -y ghc libghc-hashable-dev
# libghc-quickcheck2-dev libghc-fgl-dev libghc-ansi-terminal-dev), python3 with venv, pip reaching PyPI (for z3-solver 4.15.4.0,
# whose wheel carries the z3 binary the Haskell tools call). No Hackage, no stack:
# the Haskell tools are compiled with `ghc --make` against Debian's GHC 9.0.2 and
# the packages it ships. Not run in CI (CI has no network).
#
# Result: $PEERS_DIR/bin/{rpgsolve,issy,gensys-run,z3}, $PEERS_DIR/src/<name>,
# $PEERS_DIR/venv, and $PEERS_DIR/build-status.txt (one line per tool: ok or the reason).
set -u
PEERS_DIR=${1:-${PEERS_DIR:-/tmp/psg-peers}}
PEERS_MIRROR=${PEERS_MIRROR:-/work/.mirror}
mkdir -p "$PEERS_DIR"/{src,bin,build}
PEERS_DIR=$(cd "$PEERS_DIR" && pwd)
case "$PEERS_DIR" in
  "$(cd "$(dirname "$0")/../.." && pwd)"*) echo "PEERS_DIR must lie outside the project" >&2; exit 2 ;;
esac
STATUS="$PEERS_DIR/build-status.txt"
: >"$STATUS"
log() { echo "== $*" >&2; }

# get OWNER/NAME REV DIR [PATH...]: the files of REV (or only PATHs: some repositories
# carry large binaries a mirror may leave out) in $PEERS_DIR/src/DIR
get() {
  local repo=$1 rev=$2 dir="$PEERS_DIR/src/$3" url
  shift 3
  if [ -n "${PEERS_GIT_BASE:-}" ]; then url="$PEERS_GIT_BASE/$repo"
  else url="$PEERS_MIRROR/${repo/\//+}/repo"; fi
  if [ ! -d "$dir/.git" ]; then
    git clone -q -n "$url" "$dir" || { echo "clone of $repo from $url failed" >&2; return 1; }
  fi
  git -C "$dir" checkout -q "$rev" -- "${@:-.}" || { echo "checkout of $repo $rev failed" >&2; return 1; }
  echo "$repo $(git -C "$dir" rev-parse "$rev^{commit}")" >>"$PEERS_DIR/src/REVISIONS"
}
: >"$PEERS_DIR/src/REVISIONS" 2>/dev/null || true

# --- z3 4.15.4 and GenSys's Python: one venv --------------------------------------
# z3-solver 5.x's qe2 tactic drops quantifier-free goals, so pin 4.15.x.
log "venv with z3-solver 4.15.4.0"
if [ ! -x "$PEERS_DIR/venv/bin/python" ]; then python3 -m venv "$PEERS_DIR/venv"; fi
"$PEERS_DIR/venv/bin/pip" install -q z3-solver==4.15.4.0 >"$PEERS_DIR/build/pip.log" 2>&1
Z3=$(ls "$PEERS_DIR"/venv/bin/z3 2>/dev/null || find "$PEERS_DIR/venv" -path '*bin/z3' -type f | head -1)
if [ -n "$Z3" ] && "$Z3" --version >/dev/null 2>&1; then
  ln -sf "$Z3" "$PEERS_DIR/bin/z3"
  echo "z3 ok $("$Z3" --version)" >>"$STATUS"
else
  echo "z3 FAILED: no z3 binary in the z3-solver wheel (see build/pip.log)" >>"$STATUS"
fi

# --- benchmark repositories (the peers' input files) ------------------------------
log "benchmark repositories"
get shaunazzopardi/sweap HEAD sweap benchmarks || echo "sweap clone FAILED" >>"$STATUS"
get phheim/infinite-state-reactive-synthesis-benchmarks HEAD isrs-benchmarks \
  || echo "isrs-benchmarks clone FAILED" >>"$STATUS"
# The published Cinderella games (rpgs/popl24-cinderella-{14,20,25,30}.rpg, BReal
# buckets) are in the repository's commit a06c67e; a mirror that lacks rpgs/ leaves
# them to be put into $PEERS_DIR/published by hand (README.md says from where).
mkdir -p "$PEERS_DIR/published"
PUBLISHED=a06c67e2b450ae2e3af59705fa511d072db0ed3c
if git -C "$PEERS_DIR/src/isrs-benchmarks" checkout -q "$PUBLISHED" -- rpgs 2>/dev/null; then
  cp "$PEERS_DIR"/src/isrs-benchmarks/rpgs/popl24-cinderella-*.rpg "$PEERS_DIR/published/"
fi
if ls "$PEERS_DIR"/published/popl24-cinderella-{14,20,25,30}.rpg >/dev/null 2>&1; then
  echo "published Cinderella files ok" >>"$STATUS"
else
  echo "published Cinderella files MISSING: put rpgs/popl24-cinderella-{14,20,25,30}.rpg of phheim/infinite-state-reactive-synthesis-benchmarks $PUBLISHED into $PEERS_DIR/published" >>"$STATUS"
fi

# --- GenSys -------------------------------------------------------------------------
log "GenSys"
if get stanlysamuel/gensys HEAD gensys gensys benchmarks setup.py; then
  cat >"$PEERS_DIR/bin/gensys-run" <<EOS
#!/usr/bin/env bash
# gensys-run FILE.py ARGS...: runs a GenSys benchmark script with the venv's z3.
export PYTHONPATH="$PEERS_DIR/src/gensys\${PYTHONPATH:+:\$PYTHONPATH}"
exec "$PEERS_DIR/venv/bin/python" "\$@"
EOS
  chmod +x "$PEERS_DIR/bin/gensys-run"
  (cd "$PEERS_DIR/src/gensys/benchmarks" && timeout 120 "$PEERS_DIR/bin/gensys-run" repairLock.py) \
    >"$PEERS_DIR/build/gensys-check.log" 2>&1
  if grep -q '^REALIZABLE' "$PEERS_DIR/build/gensys-check.log"; then
    echo "gensys ok" >>"$STATUS"
  else
    echo "gensys FAILED: repairLock.py did not print REALIZABLE (see build/gensys-check.log)" >>"$STATUS"
  fi
else
  echo "gensys FAILED: no source" >>"$STATUS"
fi

# --- rpgsolve -------------------------------------------------------------------------
# Its cabal file needs only base, containers, process: all ship with GHC.
log "rpgsolve"
if get phheim/rpgsolve HEAD rpgsolve; then
  (cd "$PEERS_DIR/src/rpgsolve" &&
   ghc --make -O2 -isrc/lib -outputdir "$PEERS_DIR/build/rpgsolve" \
       src/tools/solve/Main.hs -o "$PEERS_DIR/bin/rpgsolve") >"$PEERS_DIR/build/rpgsolve.log" 2>&1
  if [ -x "$PEERS_DIR/bin/rpgsolve" ]; then echo "rpgsolve ok" >>"$STATUS"
  else echo "rpgsolve FAILED: ghc --make failed, see build/rpgsolve.log: $(grep -m1 -A2 error "$PEERS_DIR/build/rpgsolve.log" | tr '\n' ' ')" >>"$STATUS"; fi
else
  echo "rpgsolve FAILED: no source" >>"$STATUS"
fi

# --- Issy -----------------------------------------------------------------------------
# issy.cabal: base, containers, process, hanoi, finite, tsl; the last three are
# stack extra-deps (git, pinned commits below, from Issy's stack.yaml). finite needs
# hashable, QuickCheck, template-haskell (Debian: libghc-hashable-dev,
# libghc-quickcheck2-dev); hanoi parsec; tsl parsec, mtl, array (GHC ships those)
# and fgl, ansi-terminal (libghc-fgl-dev, libghc-ansi-terminal-dev).
log "Issy"
ok=1
get phheim/issy v1.0-CAV25 issy || ok=0
get phheim/hanoi cd8b7ea2b1e10a601a4b9a8f9e06379045dde8a0 hanoi || ok=0
get phheim/finite af77f552896e082403fa95a6c7e02f669535930a finite || ok=0
get phheim/tsltools bfb795c08dceabb12dc78334f73aeda71b6b630c tsltools || ok=0
if [ $ok = 1 ]; then
  S="$PEERS_DIR/src"
  (cd "$S/issy" &&
   ghc --make -O2 -isrc/lib -i"$S/hanoi/src/lib" -i"$S/finite/src/lib" -i"$S/tsltools/src/lib" \
       -outputdir "$PEERS_DIR/build/issy" src/issy/Main.hs -o "$PEERS_DIR/bin/issy") \
     >"$PEERS_DIR/build/issy.log" 2>&1
  if [ -x "$PEERS_DIR/bin/issy" ]; then echo "issy ok" >>"$STATUS"
  else echo "issy FAILED: ghc --make failed, see build/issy.log: $(grep -m1 -A3 error "$PEERS_DIR/build/issy.log" | tr '\n' ' ')" >>"$STATUS"; fi
else
  echo "issy FAILED: no source" >>"$STATUS"
fi

# --- Issy, later: the newest commit of its main branch that builds from the mirrors ----
# Issy's main has moved on to a refactored hanoi (12167c8, pinned since 2558a5e of
# 2026-01-27) that the mirror of phheim/hanoi does not have; a60c900 (2026-01-27, the
# commit before, 70 commits before tag v3.0) is the newest that builds against the
# mirror's heads of hanoi (cd8b7ea), finite (af77f55) and tsltools (686da01), which are
# also what its stack.yaml pins. It is faster than v1.0-CAV25 on several games.
ISSY_LATER=${ISSY_LATER:-a60c90087177c29c9c3159bd596e5d0426c38dfa}
log "Issy $ISSY_LATER (issy-main)"
ok=1
get phheim/issy "$ISSY_LATER" issy-main || ok=0
get phheim/tsltools 686da01befd8a442985631c1d164fc1c76c54bbc tsltools-686da01 || ok=0
if [ $ok = 1 ]; then
  S="$PEERS_DIR/src"
  (cd "$S/issy-main" &&
   ghc --make -O2 -isrc/lib -i"$S/hanoi/src/lib" -i"$S/finite/src/lib" -i"$S/tsltools-686da01/src/lib" \
       -outputdir "$PEERS_DIR/build/issy-main" src/issy/Main.hs -o "$PEERS_DIR/bin/issy-main") \
     >"$PEERS_DIR/build/issy-main.log" 2>&1
  if [ -x "$PEERS_DIR/bin/issy-main" ]; then echo "issy-main ok ($ISSY_LATER)" >>"$STATUS"
  else echo "issy-main FAILED: ghc --make failed, see build/issy-main.log: $(grep -m1 -A3 error "$PEERS_DIR/build/issy-main.log" | tr '\n' ' ')" >>"$STATUS"; fi
else
  echo "issy-main FAILED: no source" >>"$STATUS"
fi

cat "$STATUS"
