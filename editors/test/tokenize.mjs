#!/usr/bin/env node
// Tokenizes .psg files with the real TextMate engine (vscode-textmate +
// vscode-oniguruma, as VS Code does) using editors/vscode/syntaxes/psg.tmLanguage.json,
// and checks:
//   * the VS Code extension manifest and language configuration;
//   * snapshots: editors/test/snapshots/<path>.tokens for every examples/**/*.psg
//     and editors/test/fixtures/*.psg (UPDATE_SNAPSHOTS=1 rewrites them; a missing
//     snapshot fails when CI=true and is written otherwise; a snapshot with no
//     source file fails when CI=true and is deleted by UPDATE_SNAPSHOTS=1);
//   * invariants on every file: each non-blank character has a scope besides
//     source.psg, keywords never get identifier scopes and identifiers never get
//     keyword scopes;
//   * scope assertions written as comments in editors/test/fixtures/*.psg:
//         x' == x + 2
//     //  ^ variable.other.primed.psg -keyword
//     A caret marks a column of the nearest line above that is not an assertion;
//     `<-` marks the column where the `//` starts. Each listed scope must be a
//     prefix (at a dot) of one of the token's scopes; `-scope` must not be.
//
// Prints one line per check and, last, `tokenize: N passed, M failed`.
// Usage: node editors/test/tokenize.mjs [--verbose]

import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const require = createRequire(import.meta.url);
const vsctm = require('vscode-textmate');
const oniguruma = require('vscode-oniguruma');

const here = path.dirname(fileURLToPath(import.meta.url));
const root = path.resolve(here, '..', '..');
const grammarPath = path.join(root, 'editors/vscode/syntaxes/psg.tmLanguage.json');
const snapshotDir = path.join(here, 'snapshots');
const fixtureDir = path.join(here, 'fixtures');

const env = process.env;
const truthy = (v) => v !== undefined && v !== '' && v !== '0' && v.toLowerCase() !== 'false';
const UPDATE = truthy(env.UPDATE_SNAPSHOTS);
const CI = truthy(env.CI);
const VERBOSE = process.argv.includes('--verbose');

let passed = 0;
let failed = 0;
function pass(name) {
  passed++;
  console.log(`ok      ${name}`);
}
function fail(name, details) {
  failed++;
  console.log(`FAILED  ${name}`);
  for (const line of [].concat(details ?? [])) console.log(`        ${line}`);
}
function check(name, fn) {
  let problems;
  try {
    problems = fn();
  } catch (e) {
    problems = [String(e && e.stack ? e.stack : e)];
  }
  if (problems && problems.length) fail(name, problems);
  else pass(name);
}

const rel = (p) => path.relative(root, p).split(path.sep).join('/');

function walk(dir, out = []) {
  if (!fs.existsSync(dir)) return out;
  for (const entry of fs.readdirSync(dir, { withFileTypes: true })) {
    const p = path.join(dir, entry.name);
    if (entry.isDirectory()) walk(p, out);
    else if (entry.isFile() && entry.name.endsWith('.psg')) out.push(p);
  }
  return out;
}

// ------------------------------------------------------------------ the engine

async function loadGrammar() {
  const wasmPath = path.join(path.dirname(require.resolve('vscode-oniguruma')), 'onig.wasm');
  const buf = fs.readFileSync(wasmPath);
  await oniguruma.loadWASM(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength));
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async (scopeName) => {
      if (scopeName !== 'source.psg') return null;
      return vsctm.parseRawGrammar(fs.readFileSync(grammarPath, 'utf8'), grammarPath);
    },
  });
  const grammar = await registry.loadGrammar('source.psg');
  if (!grammar) throw new Error(`could not load ${rel(grammarPath)}`);
  return grammar;
}

/** @returns {{line: number, start: number, end: number, scopes: string[], text: string}[][]} tokens per line (0-based columns, end exclusive) */
function tokenize(grammar, source) {
  const lines = source.split(/\r?\n/);
  if (lines.length && lines[lines.length - 1] === '') lines.pop();
  let stack = vsctm.INITIAL;
  const out = [];
  lines.forEach((text, i) => {
    const r = grammar.tokenizeLine(text, stack, 10000);
    if (r.stoppedEarly) throw new Error(`tokenizing line ${i + 1} timed out`);
    stack = r.ruleStack;
    out.push(r.tokens.map((t) => ({
      line: i + 1,
      start: t.startIndex,
      end: Math.min(t.endIndex, text.length),
      scopes: t.scopes,
      text: text.slice(t.startIndex, Math.min(t.endIndex, text.length)),
    })).filter((t) => t.end > t.start));
  });
  return { lines, tokens: out };
}

function renderSnapshot(file, tokens) {
  const rows = [
    `# ${file}: TextMate tokens from editors/vscode/syntaxes/psg.tmLanguage.json`,
    '# line:first-last (1-based columns, inclusive) scopes (source.psg omitted) "text"; blank tokens omitted',
    '# regenerate: UPDATE_SNAPSHOTS=1 bash editors/ci.sh',
  ];
  for (const lineTokens of tokens) {
    for (const t of lineTokens) {
      if (t.text.trim() === '') continue;
      const scopes = t.scopes.filter((s) => s !== 'source.psg');
      rows.push(`${t.line}:${t.start + 1}-${t.end} ${scopes.length ? scopes.join(' ') : 'source.psg'} ${JSON.stringify(t.text)}`);
    }
  }
  return rows.join('\n') + '\n';
}

// ------------------------------------------------------------------ keywords

/** The reserved words: the \b(a|b|...)\b alternations of repository.keywords. */
function grammarKeywords(raw) {
  const words = new Set();
  for (const p of raw.repository.keywords.patterns) {
    const m = /^\\b\(([a-z|]+)\)\\b$/.exec(p.match);
    if (!m) throw new Error(`repository.keywords pattern is not \\b(a|b)\\b: ${p.match}`);
    for (const w of m[1].split('|')) words.add(w);
  }
  return words;
}

const IDENT = /^[A-Za-z_][A-Za-z0-9_]*$/;
const hasScope = (scopes, prefix) =>
  scopes.some((s) => s === prefix || s.startsWith(prefix + '.'));

function invariants(tokens, keywords) {
  const problems = [];
  for (const lineTokens of tokens) {
    for (const t of lineTokens) {
      const where = `${t.line}:${t.start + 1}-${t.end} ${JSON.stringify(t.text)} [${t.scopes.join(' ')}]`;
      const inComment = hasScope(t.scopes, 'comment');
      if (t.text.trim() !== '' && t.scopes.length < 2) {
        problems.push(`no scope: ${where}`);
      }
      if (inComment || !IDENT.test(t.text)) continue;
      const keywordish = ['keyword', 'storage', 'support.type', 'constant.language']
        .some((p) => hasScope(t.scopes, p));
      const identish = ['variable', 'entity.name'].some((p) => hasScope(t.scopes, p));
      if (keywords.has(t.text)) {
        if (!keywordish || identish) problems.push(`keyword scoped as a name: ${where}`);
      } else if (keywordish) {
        problems.push(`name scoped as a keyword: ${where}`);
      }
    }
  }
  return problems;
}

// ------------------------------------------------------------------ assertions

const ASSERTION = /^(\s*)\/\/(\s*)(<-|\^+)((?:\s+-?[A-Za-z0-9_.-]+)+)\s*$/;

function assertions(file, lines, tokens) {
  const results = [];
  let target = -1;
  lines.forEach((text, i) => {
    const m = ASSERTION.exec(text);
    if (!m) {
      target = i;
      return;
    }
    const name = `scope ${file}:${i + 1}`;
    if (target < 0) {
      results.push([name, ['assertion before any line']]);
      return;
    }
    const columns = [];
    if (m[3] === '<-') columns.push(m[1].length);
    else {
      const first = m[1].length + 2 + m[2].length;
      for (let c = 0; c < m[3].length; c++) columns.push(first + c);
    }
    const wanted = m[4].trim().split(/\s+/);
    const problems = [];
    for (const col of columns) {
      const tok = tokens[target].find((t) => t.start <= col && col < t.end);
      const scopes = tok ? tok.scopes : [];
      for (const w of wanted) {
        const negated = w.startsWith('-');
        const s = negated ? w.slice(1) : w;
        if (hasScope(scopes, s) === negated) {
          problems.push(`line ${target + 1} column ${col + 1} ${JSON.stringify(lines[target][col] ?? '')}: `
            + `${negated ? 'unexpected' : 'expected'} ${s} in [${scopes.join(' ')}]`);
        }
      }
    }
    results.push([name, problems]);
  });
  return results;
}

// ------------------------------------------------------------------ main

async function main() {
  const raw = JSON.parse(fs.readFileSync(grammarPath, 'utf8'));

  check('vscode manifest and language configuration', () => {
    const problems = [];
    const ext = path.join(root, 'editors/vscode');
    const pkg = JSON.parse(fs.readFileSync(path.join(ext, 'package.json'), 'utf8'));
    const lang = (pkg.contributes?.languages ?? []).find((l) => l.id === 'psg');
    const gram = (pkg.contributes?.grammars ?? []).find((g) => g.language === 'psg');
    if (pkg.name !== 'psg') problems.push(`package name is ${pkg.name}`);
    if (!lang) problems.push('no language psg');
    else {
      if (!(lang.extensions ?? []).includes('.psg')) problems.push('language psg lacks extension .psg');
      const conf = JSON.parse(fs.readFileSync(path.join(ext, lang.configuration), 'utf8'));
      if (conf.comments?.lineComment !== '//') problems.push('lineComment is not //');
      if (JSON.stringify(conf.comments?.blockComment) !== '["/*","*/"]') problems.push('blockComment is not /* */');
      for (const pair of ['()', '[]', '{}']) {
        if (!conf.brackets?.some((b) => b.join('') === pair)) problems.push(`bracket ${pair} missing`);
        if (!conf.autoClosingPairs?.some((b) => b.open + b.close === pair)) problems.push(`auto-closing ${pair} missing`);
      }
    }
    if (!gram) problems.push('no grammar for psg');
    else {
      if (gram.scopeName !== 'source.psg') problems.push(`grammar scopeName is ${gram.scopeName}`);
      if (path.resolve(ext, gram.path) !== grammarPath) problems.push(`grammar path is ${gram.path}`);
    }
    if (raw.scopeName !== 'source.psg') problems.push(`tmLanguage scopeName is ${raw.scopeName}`);
    return problems;
  });

  const keywords = grammarKeywords(raw);
  const grammar = await loadGrammar();

  const files = [
    ...walk(path.join(root, 'examples')).sort(),
    ...walk(fixtureDir).filter((p) => path.dirname(p) === fixtureDir).sort(),
  ];
  if (files.length === 0) fail('files to tokenize', ['no .psg file found']);

  const expectedSnapshots = new Set();
  for (const abs of files) {
    const file = rel(abs);
    const { lines, tokens } = tokenize(grammar, fs.readFileSync(abs, 'utf8'));
    const snap = renderSnapshot(file, tokens);
    const snapPath = path.join(snapshotDir, `${file}.tokens`);
    expectedSnapshots.add(path.resolve(snapPath));

    check(`snapshot ${file}`, () => {
      if (UPDATE) {
        fs.mkdirSync(path.dirname(snapPath), { recursive: true });
        if (!fs.existsSync(snapPath) || fs.readFileSync(snapPath, 'utf8') !== snap) {
          fs.writeFileSync(snapPath, snap);
          console.log(`        wrote ${rel(snapPath)}`);
        }
        return [];
      }
      if (!fs.existsSync(snapPath)) {
        if (CI) return [`missing ${rel(snapPath)}: run UPDATE_SNAPSHOTS=1 bash editors/ci.sh`];
        fs.mkdirSync(path.dirname(snapPath), { recursive: true });
        fs.writeFileSync(snapPath, snap);
        console.log(`        wrote new ${rel(snapPath)}`);
        return [];
      }
      const old = fs.readFileSync(snapPath, 'utf8');
      if (old === snap) return [];
      return diff(old, snap).concat([`(UPDATE_SNAPSHOTS=1 bash editors/ci.sh rewrites ${rel(snapPath)})`]);
    });

    check(`invariants ${file}`, () => invariants(tokens, keywords));

    if (path.dirname(abs) === fixtureDir) {
      for (const [name, problems] of assertions(file, lines, tokens)) {
        if (problems.length) fail(name, problems);
        else if (VERBOSE) pass(name);
        else passed++;
      }
    }
  }

  // Snapshots whose source file is gone.
  for (const snapPath of listTokens(snapshotDir)) {
    if (expectedSnapshots.has(path.resolve(snapPath))) continue;
    if (UPDATE) {
      fs.rmSync(snapPath);
      console.log(`        deleted stale ${rel(snapPath)}`);
    } else if (CI) {
      fail(`stale snapshot ${rel(snapPath)}`, ['its .psg file is gone: run UPDATE_SNAPSHOTS=1 bash editors/ci.sh']);
    } else {
      console.log(`warning: stale snapshot ${rel(snapPath)} (UPDATE_SNAPSHOTS=1 deletes it)`);
    }
  }
}

function listTokens(dir, out = []) {
  if (!fs.existsSync(dir)) return out;
  for (const entry of fs.readdirSync(dir, { withFileTypes: true })) {
    const p = path.join(dir, entry.name);
    if (entry.isDirectory()) listTokens(p, out);
    else if (entry.isFile() && entry.name.endsWith('.tokens')) out.push(p);
  }
  return out;
}

/** A short line diff: the first differing lines, with line numbers. */
function diff(oldText, newText) {
  const a = oldText.split('\n');
  const b = newText.split('\n');
  const out = [];
  const n = Math.max(a.length, b.length);
  for (let i = 0; i < n && out.length < 40; i++) {
    if (a[i] === b[i]) continue;
    if (a[i] !== undefined) out.push(`- ${i + 1}: ${a[i]}`);
    if (b[i] !== undefined) out.push(`+ ${i + 1}: ${b[i]}`);
  }
  if (out.length >= 40) out.push('...');
  return out;
}

main()
  .catch((e) => fail('tokenize', [String(e && e.stack ? e.stack : e)]))
  .finally(() => {
    console.log(`tokenize: ${passed} passed, ${failed} failed`);
    process.exitCode = failed ? 1 : 0;
  });
