#!/usr/bin/env bash
# Checks the editor support in editors/ (see editors/README.md):
#   * keyword lists of every editor file against docs/language.md;
#   * the VS Code TextMate grammar, tokenized by vscode-textmate + vscode-oniguruma:
#     snapshots (editors/test/snapshots), invariants and scope assertions;
#   * the tree-sitter grammar: generate, corpus + highlight tests, and a parse of
#     every examples/**/*.psg and editors/test/fixtures/*.psg without ERROR/MISSING;
#   * the Vim syntax (Vim and, when installed, Neovim), headless;
#   * the VS Code extension's language client (editors/test/client.mjs).
# Installs what is missing: npm packages into editors/test/node_modules (npm ci),
# editors/vscode/node_modules (npm ci: vscode-languageclient), tree-sitter-cli from crates.io (cargo install, takes minutes once), Vim (apt-get).
# Works from any directory. Ends with `editors: N passed, M failed`; exits non-zero
# when anything failed.
#   UPDATE_SNAPSHOTS=1 bash editors/ci.sh   rewrites the token snapshots
#   CI=true bash editors/ci.sh              a missing snapshot is a failure
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$PWD
TREE_SITTER_CLI_VERSION=${TREE_SITTER_CLI_VERSION:-0.27.1}
export PATH="$PATH:${CARGO_HOME:-$HOME/.cargo}/bin"

passed=0
failed=0
log=$(mktemp -d)
trap 'rm -rf "$log"' EXIT

ok() { passed=$((passed + 1)); echo "ok      $*"; }
not_ok() { failed=$((failed + 1)); echo "FAILED  $*"; }
section() { echo; echo "== $*"; }
indent() { sed 's/^/        /'; }

# Adds the counts of a `NAME: N passed, M failed` line from a log file; a run
# with no such line, or one that failed with no failure counted, is a failure.
add_counts() { # add_counts LOGFILE NAME EXIT_CODE
  local line p f
  line=$(grep -E "^$2: [0-9]+ passed, [0-9]+ failed$" "$1" | tail -n 1 || true)
  if [[ -z $line ]]; then
    not_ok "$2 (exit code $3, no summary line)"
    return
  fi
  p=$(sed -E 's/.*: ([0-9]+) passed.*/\1/' <<<"$line")
  f=$(sed -E 's/.*, ([0-9]+) failed/\1/' <<<"$line")
  passed=$((passed + p))
  failed=$((failed + f))
  if [[ $3 -ne 0 && $f -eq 0 ]]; then not_ok "$2 (exit code $3)"; fi
}

as_root() {
  if [[ $(id -u) -eq 0 ]]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else return 1; fi
}

apt_install() {
  command -v apt-get >/dev/null || return 1
  as_root apt-get update -qq && DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "$@"
}

# ---------------------------------------------------------------------- tools
section "tools"
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "node/npm not found: installing Debian's nodejs and npm"
  apt_install nodejs npm || true
fi

npm_ready() {
  node -e '
    const fs = require("fs");
    const lock = JSON.parse(fs.readFileSync("editors/test/package-lock.json", "utf8"));
    for (const [p, info] of Object.entries(lock.packages)) {
      if (!p) continue;
      const v = JSON.parse(fs.readFileSync("editors/test/" + p + "/package.json", "utf8")).version;
      if (v !== info.version) process.exit(1);
    }' 2>/dev/null
}
if command -v npm >/dev/null; then
  if npm_ready; then
    echo "editors/test/node_modules is up to date"
  else
    echo "npm ci in editors/test"
    (cd editors/test && npm ci --no-audit --no-fund --loglevel=error) || echo "npm ci failed"
  fi
  if [[ -f editors/vscode/node_modules/vscode-languageclient/package.json ]] &&
    [[ $(node -p 'require("./editors/vscode/node_modules/vscode-languageclient/package.json").version') == \
      $(node -p 'require("./editors/vscode/package.json").dependencies["vscode-languageclient"]') ]]; then
    echo "editors/vscode/node_modules is up to date"
  else
    echo "npm ci in editors/vscode"
    (cd editors/vscode && npm ci --no-audit --no-fund --loglevel=error) || echo "npm ci failed"
  fi
fi

ts_version() { tree-sitter --version 2>/dev/null | awk '{print $2}'; }
if ! command -v tree-sitter >/dev/null; then
  echo "tree-sitter not found: cargo install tree-sitter-cli $TREE_SITTER_CLI_VERSION (a few minutes)"
  cargo install tree-sitter-cli --locked --version "$TREE_SITTER_CLI_VERSION" 2>&1 | tail -n 3 || true
fi
if command -v tree-sitter >/dev/null; then
  case $(ts_version) in
    0.1* | 0.2[0-4].*)
      echo "tree-sitter $(ts_version) is too old: cargo install tree-sitter-cli $TREE_SITTER_CLI_VERSION"
      cargo install tree-sitter-cli --locked --force --version "$TREE_SITTER_CLI_VERSION" 2>&1 | tail -n 3 || true
      ;;
  esac
fi

vims=()
command -v vim >/dev/null && vims+=(vim)
command -v nvim >/dev/null && vims+=(nvim)
if [[ ${#vims[@]} -eq 0 ]]; then
  echo "vim not found: installing Debian's vim"
  apt_install vim >/dev/null || true
  command -v vim >/dev/null && vims+=(vim)
fi

echo "node $(node --version 2>/dev/null || echo missing), npm $(npm --version 2>/dev/null || echo missing)," \
  "tree-sitter $(ts_version || true), vim: ${vims[*]:-missing}"

# Every model: the examples (whatever is there at run time) and the fixtures.
mapfile -t models < <(
  { find examples -name '*.psg' -type f 2>/dev/null | LC_ALL=C sort
    find editors/test/fixtures -maxdepth 1 -name '*.psg' -type f | LC_ALL=C sort; }
)
echo "${#models[@]} .psg files"

# ---------------------------------------------------------------------- keywords
section "keywords (editors vs docs/language.md)"
code=0
node editors/test/keywords.mjs >"$log/keywords" 2>&1 || code=$?
cat "$log/keywords"
add_counts "$log/keywords" keywords "$code"

# ---------------------------------------------------------------------- TextMate
section "TextMate grammar (vscode-textmate)"
code=0
node editors/test/tokenize.mjs >"$log/tokenize" 2>&1 || code=$?
cat "$log/tokenize"
add_counts "$log/tokenize" tokenize "$code"

# ---------------------------------------------------------------------- tree-sitter
section "tree-sitter grammar"
if ! command -v tree-sitter >/dev/null; then
  not_ok "tree-sitter: not installed"
else
  ts_dir=editors/tree-sitter-psg
  if (cd "$ts_dir" && tree-sitter generate) >"$log/generate" 2>&1; then
    ok "tree-sitter generate"
  else
    not_ok "tree-sitter generate"
    indent <"$log/generate"
  fi

  if grep -nE '\((ERROR|MISSING)' "$ts_dir"/test/corpus/*.txt >"$log/corpus-errors"; then
    not_ok "tree-sitter corpus: expected trees contain ERROR or MISSING"
    indent <"$log/corpus-errors"
  else
    ok "tree-sitter corpus: no expected tree has ERROR or MISSING"
  fi

  code=0
  (cd "$ts_dir" && tree-sitter test) >"$log/ts-test" 2>&1 || code=$?
  sed -E 's/\x1b\[[0-9;]*m//g' "$log/ts-test" >"$log/ts-test.txt"
  cat "$log/ts-test.txt"
  t_pass=$(grep -c '✓' "$log/ts-test.txt" || true)
  t_fail=$(grep -c '✗' "$log/ts-test.txt" || true)
  passed=$((passed + t_pass))
  failed=$((failed + t_fail))
  echo "tree-sitter test: $t_pass passed, $t_fail failed (exit code $code)"
  if [[ $code -ne 0 && $t_fail -eq 0 ]]; then not_ok "tree-sitter test (exit code $code)"; fi
  if [[ $t_pass -eq 0 ]]; then not_ok "tree-sitter test ran no test"; fi

  for f in "${models[@]}"; do
    code=0
    (cd "$ts_dir" && tree-sitter parse --no-ranges "$root/$f") >"$log/parse" 2>&1 || code=$?
    if [[ $code -eq 0 ]] && ! grep -qE 'ERROR|MISSING' "$log/parse"; then
      ok "tree-sitter parse $f"
    else
      not_ok "tree-sitter parse $f (exit code $code)"
      grep -v 'parser directories\|init-config\|configuration file\|language grammars' "$log/parse" | indent
    fi
  done
fi

# ---------------------------------------------------------------------- Vim
section "Vim syntax"
if [[ ${#vims[@]} -eq 0 ]]; then
  not_ok "vim: neither vim nor nvim is installed"
fi
for v in "${vims[@]}"; do
  code=0
  out="$log/$v.out"
  rm -f "$out"
  if [[ $v == nvim ]]; then
    PSG_VIM_OUT=$out timeout 120 nvim --headless -u NONE -i NONE -n \
      --cmd "set rtp^=$root/editors/vim" -S editors/test/vim-syntax.vim "${models[@]}" \
      </dev/null >"$log/$v.log" 2>&1 || code=$?
  else
    PSG_VIM_OUT=$out timeout 120 vim -N -u NONE -i NONE -n -es \
      --cmd "set rtp^=$root/editors/vim" -S editors/test/vim-syntax.vim "${models[@]}" \
      </dev/null >"$log/$v.log" 2>&1 || code=$?
  fi
  if [[ -f $out ]]; then
    sed "s/^vim: /$v: /; s/^\(ok\|FAILED\)\( *\)vim /\1\2$v /" "$out" | tee "$log/$v.res"
  else
    touch "$log/$v.res"
    indent <"$log/$v.log"
  fi
  add_counts "$log/$v.res" "$v" "$code"
done

# ---------------------------------------------------------------------- VS Code client
section "VS Code language client"
code=0
node editors/test/client.mjs >"$log/client" 2>&1 || code=$?
cat "$log/client"
add_counts "$log/client" client "$code"

# ---------------------------------------------------------------------- summary
echo
echo "editors: $passed passed, $failed failed"
[[ $failed -eq 0 ]]
