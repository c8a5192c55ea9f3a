#!/bin/bash
# The partial-information families of issue 26, as a table: verdict, median time,
# iterations, predicates, abstract states of the last iteration, the certificate's
# size (knowledge sets of a knowledge strategy, memory states of a controller, trees'
# nodes), peak memory. Release build, one helper thread (PSG_THREADS=1), a time limit
# per run (LIMIT, default 120 s), RUNS runs per model (default 1; the median is shown).
#
# usage: benches/partial/run.sh [FILTER]   (FILTER: a substring of the model names)
set -euo pipefail
cd "$(dirname "$0")/../.."
psg=${PSG:-target/release/psg}
[ -x "$psg" ] || cargo build --release --quiet
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
bash benches/partial/models.sh "$out/models" >/dev/null
python3 - "$psg" "$out" "${LIMIT:-120}" "${RUNS:-1}" "${1:-}" <<'PY'
import json, os, re, statistics, subprocess, sys, time
psg, out, limit, runs, only = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
models = os.path.join(out, "models")
def key(name):
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]
names = sorted((n for n in os.listdir(models) if only in n), key=key)
env = dict(os.environ, PSG_THREADS="1", NO_COLOR="1")
print(f"{'model':40} {'expected':13} {'verdict':13} {'seconds':>8} {'iter':>5} {'preds':>6} {'states':>7} {'cert':>7} {'MB':>6}")
for name in names:
    path = os.path.join(models, name)
    expected = re.search(r"// expect: (\w+)", open(path).read()).group(1)
    times, last = [], None
    for _ in range(runs):
        cert = os.path.join(out, "cert.json")
        if os.path.exists(cert):
            os.remove(cert)
        started = time.monotonic()
        done = subprocess.run(["/usr/bin/time", "-f", "%M", "-o", os.path.join(out, "mem"), psg, "solve", "--json",
                               "--no-dead-end-search", "--timeout", str(limit), "--certificate", cert, path],
                              capture_output=True, text=True, env=env)
        times.append(time.monotonic() - started)
        try:
            report = json.loads(done.stdout)
        except ValueError:
            report = {"verdict": "crashed"}
        size = "-"
        if os.path.exists(cert):
            evidence = json.load(open(cert))
            if "knowledge_strategy" in evidence:
                size = f"{len(evidence['knowledge_strategy']['sets'])}k"
            elif "controller" in evidence:
                size = f"{len(evidence['controller']['states'])}m"
            elif "counter_strategy" in evidence:
                size = f"{len(evidence['counter_strategy']['nodes'])}t"
        memory = int(open(os.path.join(out, "mem")).read().split()[-1]) // 1024
        last = (report, size, memory)
    report, size, memory = last
    print(f"{name:40} {expected:13} {report.get('verdict', '?'):13} {statistics.median(times):8.2f} "
          f"{report.get('iterations', '-')!s:>5} {len(report.get('predicates', [])):6} "
          f"{report.get('abstract_states', '-')!s:>7} {size:>7} {memory:6}", flush=True)
PY
