#!/bin/bash
# psg import over the public reactive-program-game benchmarks, as a table. It fetches
# nothing: give it the directories that hold the .rpg files (searched recursively),
# e.g. checkouts or exports of shaunazzopardi/sweap (benchmarks/rpgsolve/) and
# phheim/infinite-state-reactive-synthesis-benchmarks (rpg-format/, rpgs/):
#
#   git --git-dir=MIRROR archive HEAD benchmarks/rpgsolve | tar -x -C DIR
#
# For every file: its objective and whether it imports (safety, reach, Büchi, co-Büchi) or how
# it is refused (the code; I0010 is "parity, not supported yet", the other codes are
# parse errors). Every imported game is then solved in both encodings (`--encoding
# update` and `fused`, or those ENCODINGS names, e.g. ENCODINGS=fused) and, where
# examples/benchmarks/ has a hand-written psg model of the same game, that model too:
# verdict and seconds. Release build, one helper thread (PSG_THREADS=1), a time limit
# per run (LIMIT, default 120 s; a run still going at three times the limit is killed
# and shown as `killed`).
#
# usage: [LIMIT=S] [ENCODINGS="update fused"] benches/import/run.sh DIR [DIR ...]
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: $0 DIR [DIR ...]" >&2; exit 2; }
dirs=()
for dir in "$@"; do dirs+=("$(cd "$dir" && pwd)"); done
cd "$(dirname "$0")/../.."
psg=${PSG:-target/release/psg}
[ -x "$psg" ] || cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
python3 - "$psg" "$out" "${LIMIT:-120}" "${ENCODINGS:-update fused}" "${dirs[@]}" <<'PY'
import json, os, re, subprocess, sys, time
psg, out, limit, encodings, dirs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4].split(), sys.argv[5:]
env = dict(os.environ, PSG_THREADS="1", NO_COLOR="1")
# The hand-written psg models of the same games (examples/benchmarks/).
hand = {
    "neider-box": ["neider-box.psg", "neider-box-update.psg", "neider-box-phase.psg"],
    "neider-box-limited": ["neider-box-limited.psg"],
    "neider-diagonal": ["neider-diagonal.psg"],
    "neider-evasion": ["neider-evasion.psg"],
    "neider-follow": ["neider-follow.psg", "neider-follow-update.psg", "neider-follow-phase.psg"],
    "neider-solitary": ["neider-solitary.psg"],
    "neider-square-5x5": ["neider-square-5x5.psg"],
    "bm22-watertank-double-safety": ["watertank.psg"],
}
files = sorted(os.path.join(root, name) for d in dirs for root, _, names in os.walk(d) for name in names
               if name.endswith(".rpg"))
def solve(path):
    started = time.monotonic()
    try:
        # A run that overruns its --timeout by far is stopped (and shown as such), so
        # that the table is finished in bounded time.
        done = subprocess.run([psg, "solve", "--json", "--no-dead-end-search", "--timeout", limit, path],
                              capture_output=True, text=True, env=env, timeout=3 * int(limit) + 10)
    except subprocess.TimeoutExpired:
        return f"killed {time.monotonic() - started:.0f}s"
    seconds = time.monotonic() - started
    try:
        report = json.loads(done.stdout)
        verdict = report.get("verdict", "?")
        if verdict == "inconclusive":
            verdict += f" ({report.get('reason_kind', '?')})"
    except ValueError:
        verdict = f"exit {done.returncode}"
    return f"{verdict} {seconds:.2f}s"
objectives, refused, imported = {}, {}, []
print(f"{'file':44} {'objective':9} {'import':8} " + " ".join(f"{e:36}" for e in encodings) + " hand-written psg models")
for path in files:
    name = os.path.basename(path)[:-4]
    first = open(path, errors="replace").read().split()
    objective = first[1] if len(first) > 1 and first[0] == "type" else "?"
    objectives[objective] = objectives.get(objective, 0) + 1
    model = os.path.join(out, name + ".psg")
    done = subprocess.run([psg, "import", path, "-o", model], capture_output=True, text=True, env=env)
    if done.returncode != 0:
        code = (re.findall(r"\[(I\d{4})\]", done.stderr) or [f"exit {done.returncode}"])[0]
        refused[code] = refused.get(code, 0) + 1
        if objective != "Parity":
            print(f"{name:44} {objective:9} {code:8}")
        continue
    imported.append(name)
    results = []
    for encoding in encodings:
        subprocess.run([psg, "import", "--encoding", encoding, path, "-o", model], check=True, env=env)
        results.append(solve(model))
    others = "; ".join(f"{m}: {solve(os.path.join('examples/benchmarks', m))}" for m in hand.get(name, []))
    print(f"{name:44} {objective:9} {'ok':8} " + " ".join(f"{r:36}" for r in results) + f" {others}", flush=True)
print()
print(f"{len(files)} files; objectives: " + ", ".join(f"{k} {v}" for k, v in sorted(objectives.items())))
print(f"imported: {len(imported)}; refused: " + (", ".join(f"{k} {v}" for k, v in sorted(refused.items())) or "none"))
parsed = len(imported) + refused.get("I0010", 0)
print(f"parsed completely (imported, or refused only for the objective, I0010): {parsed} of {len(files)}")
PY
