#!/usr/bin/env bash
# The whole public suite, side by side: every reactive-program-game file of the two
# public benchmark repositories (and the published Cinderella files), solved by psg
# through `psg import` and by each peer that reads .rpg files: rpgsolve, Issy
# v1.0-CAV25 and a later Issy (`issy-main`, see README.md). GenSys reads no .rpg files.
#
# Usage: benches/peers/suite.sh [-n N] [-t SECONDS] [-o OUT.md] [PEERS_DIR] [FILE-SUBSTRING...]
#   -n N        runs per tool and file (default 5; $RUNS); a run with no answer is not repeated
#   -t SECONDS  limit per run (default 60; $LIMIT): psg's --timeout, timeout(1) for the peers
#   -o OUT.md   also write the table to OUT.md
#   PEERS_DIR   where build.sh put the tools and sources (default $PEERS_DIR, else /tmp/psg-peers)
# psg is $PSG, default target/release/psg (cargo build --release first).
#
# The files are read where build.sh put them, outside the project:
#   $PEERS_DIR/src/sweap/benchmarks/rpgsolve/*.rpg          (shaunazzopardi/sweap)
#   $PEERS_DIR/src/isrs-benchmarks/rpg-format/*.rpg         (phheim/infinite-state-...)
#   $PEERS_DIR/published/*.rpg                              (rpgs/popl24-cinderella-*.rpg of the
#                                                            same repository, see README.md)
# The runs are interleaved: run k of every tool on a file, then run k+1. Each cell is
# the median wall-clock time and the verdict; psg's cell says why it has no verdict
# when `psg import` refuses the file (its code: I0010 is an objective psg does not
# import yet). A verdict that differs between tools is marked DISAGREE. Not run in CI.
set -u
RUNS=${RUNS:-5}
LIMIT=${LIMIT:-60}
OUT=
while getopts "n:t:o:" opt; do
  case $opt in
    n) RUNS=$OPTARG ;;
    t) LIMIT=$OPTARG ;;
    o) OUT=$OPTARG ;;
    *) sed -n '2,22p' "$0" >&2; exit 2 ;;
  esac
done
shift $((OPTIND - 1))
if [ $# -gt 0 ] && [ -d "$1" ]; then PEERS_DIR=$1; shift; fi
PEERS_DIR=${PEERS_DIR:-/tmp/psg-peers}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
PSG=${PSG:-$ROOT/target/release/psg}
[ -x "$PSG" ] || { echo "no psg at $PSG: cargo build --release" >&2; exit 2; }
export PATH="$PEERS_DIR/bin:$PATH"   # the z3 4.15.4 the Haskell tools call
exec python3 - "$PSG" "$PEERS_DIR" "$RUNS" "$LIMIT" "$OUT" "$@" <<'PY'
import math, os, re, signal, statistics, subprocess, sys, tempfile, time
psg, peers, runs, limit, out, patterns = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5], sys.argv[6:]
roots = [os.path.join(peers, "src/sweap/benchmarks/rpgsolve"),
         os.path.join(peers, "src/isrs-benchmarks/rpg-format"),
         os.path.join(peers, "published")]
files = []
for root in roots:
    if os.path.isdir(root):
        files += sorted(os.path.join(folder, name) for folder, _, names in os.walk(root)
                        for name in names if name.endswith(".rpg"))
if patterns:
    files = [f for f in files if any(p in f for p in patterns)]
scratch = tempfile.mkdtemp(prefix="psg-suite-")
env = dict(os.environ, NO_COLOR="1")

def objective(path):
    with open(path, errors="replace") as text:
        found = re.search(r"^\s*type\s+(\w+)", text.read(), re.M)
    return found.group(1) if found else "?"

def timed(command, stdin=None):
    """(seconds, stdout, exit code or None when the limit stopped it)"""
    started = time.monotonic()
    # Its own process group, killed whole at the limit: rpgsolve and Issy run z3 as a
    # child, which outlived its parent and took a core from the runs after it.
    process = subprocess.Popen(command, stdin=stdin, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, env=env, start_new_session=True)
    try:
        stdout, _ = process.communicate(timeout=limit + 5)
        return time.monotonic() - started, stdout, process.returncode
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        return time.monotonic() - started, "", None
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)  # any child left behind
        except ProcessLookupError:
            pass

def psg_run(path, imported):
    seconds, _, code = timed([psg, "solve", "--timeout", str(limit), "--no-dead-end-search", imported])
    verdict = {0: "realizable", 10: "unrealizable", 20: "inconclusive"}.get(code, "timeout" if code is None else "error")
    return seconds, verdict

def peer_run(tool, path):
    if tool == "rpgsolve":
        with open(path) as stdin:
            seconds, stdout, code = timed(["rpgsolve"], stdin=stdin)
    else:
        seconds, stdout, code = timed([tool, "--rpg", "--quiet", path])
    if code is None:
        return seconds, "timeout"
    first = next((line.strip() for line in stdout.splitlines() if line.strip() in ("Realizable", "Unrealizable")), None)
    return seconds, first.lower() if first else "error"

tools = [t for t in ("rpgsolve", "issy", "issy-main") if os.access(os.path.join(peers, "bin", t), os.X_OK)]
header = ["file", "objective", "psg"] + tools + ["psg / fastest peer"]
lines = [f"psg and its peers on the public suite: median of {runs} interleaved runs, wall clock, "
         f"limit {limit} s per run, {time.strftime('%Y-%m-%d', time.gmtime())}, {os.cpu_count()} cores",
         "psg: " + subprocess.run([psg, "--version"], capture_output=True, text=True).stdout.strip()
         + "; peers' z3: " + subprocess.run(["z3", "--version"], capture_output=True, text=True).stdout.strip(),
         "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
def emit(line):
    print(line, flush=True)
    lines.append(line)
for line in lines:
    print(line, flush=True)
decided = {tool: 0 for tool in ["psg"] + tools}
fastest, ratios, disagreements = 0, [], []
for path in files:
    name = os.path.relpath(path, next(root for root in roots if path.startswith(root)))[:-4]
    kind = objective(path)
    # A file of a subfolder (finite/...) is imported next to the others.
    imported = os.path.join(scratch, name.replace(os.sep, "+") + ".psg")
    done = subprocess.run([psg, "import", path, "-o", imported], capture_output=True, text=True, env=env)
    refused = None
    if done.returncode != 0:
        code = re.search(r"I00\d\d", done.stdout + done.stderr)
        refused = f"not imported ({code.group(0) if code else 'error'})"
    results = {tool: [] for tool in ["psg"] + tools}
    stopped = set()
    for run in range(runs):
        for tool in results:
            if tool in stopped or (tool == "psg" and refused):
                continue
            seconds, verdict = psg_run(path, imported) if tool == "psg" else peer_run(tool, path)
            results[tool].append((seconds, verdict))
            if verdict not in ("realizable", "unrealizable"):
                stopped.add(tool)
    cells, verdicts, times = [], {}, {}
    for tool, got in results.items():
        if not got:
            cells.append(refused or "-")
            continue
        verdict = got[-1][1]
        median = statistics.median(s for s, _ in got)
        if verdict in ("realizable", "unrealizable"):
            verdicts[tool], times[tool] = verdict, median
            decided[tool] += 1
            cells.append(f"{verdict} {median:.2f} s")
        elif verdict == "timeout":
            cells.append(f"no answer in {limit} s")
        else:
            cells.append(f"{verdict} ({median:.2f} s)")
    if len(set(verdicts.values())) > 1:
        disagreements.append(name)
        cells[-1] += " DISAGREE"
    peer_times = [times[t] for t in tools if t in times]
    ratio = "-"
    if "psg" in times and peer_times:
        r = times["psg"] / min(peer_times)
        ratios.append(r)
        ratio = f"{r:.2f}"
        fastest += r <= 1
    emit(f"| {name} | {kind} | " + " | ".join(cells) + f" | {ratio} |")
summary = (f"\n{len(files)} files; decided: " + ", ".join(f"{tool} {count}" for tool, count in decided.items())
           + f"; psg fastest on {fastest} of {len(ratios)} files decided by psg and a peer"
           + (f"; geometric mean of psg / fastest peer {math.exp(sum(map(math.log, ratios)) / len(ratios)):.2f}" if ratios else "")
           + f"; verdict disagreements: {', '.join(disagreements) if disagreements else 'none'}")
emit(summary)
if out:
    with open(out, "w") as table:
        table.write("\n".join(lines) + "\n")
PY
