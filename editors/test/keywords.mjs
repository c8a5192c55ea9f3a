#!/usr/bin/env node
// Checks that the keyword lists of the editor files agree with the Keywords
// line of docs/language.md (tests/it/editors.rs checks them against
// psg::syntax::KEYWORDS; this check needs no Rust build). The extraction rules
// are the same as in tests/it/editors.rs:
//   * tmLanguage: every repository.keywords pattern is \b(a|b|...)\b;
//   * Vim: the `syn keyword GROUP words...` lines between the BEGIN/END KEYWORDS
//     markers of syntax/psg.vim (option words like skipwhite excluded);
//   * grammar.js: the quoted words between the BEGIN/END KEYWORDS markers;
//   * highlights.scm: the quoted words between the BEGIN/END KEYWORDS markers.
// Prints `keywords: N passed, M failed` last.

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const read = (p) => fs.readFileSync(path.join(root, p), 'utf8');

function between(text, file) {
  const begin = text.indexOf('BEGIN KEYWORDS');
  const end = text.indexOf('END KEYWORDS');
  if (begin < 0 || end < begin) throw new Error(`${file}: no BEGIN KEYWORDS ... END KEYWORDS section`);
  // from the line after the BEGIN marker to the line of the END marker
  return text.slice(text.indexOf('\n', begin) + 1, text.lastIndexOf('\n', end));
}

const VIM_OPTIONS = new Set(['contained', 'skipwhite', 'skipnl', 'skipempty', 'transparent', 'display', 'conceal', 'extend', 'fold']);

const extractors = {
  'docs/language.md': (t) => {
    const m = /Keywords[^\n]*:\s*\n?\s*`([^`]+)`/.exec(t);
    if (!m) throw new Error('no "Keywords ...: `...`" in docs/language.md');
    return m[1].split(/\s+/).filter(Boolean);
  },
  'editors/vscode/syntaxes/psg.tmLanguage.json': (t) => {
    const words = [];
    for (const p of JSON.parse(t).repository.keywords.patterns) {
      const m = /^\\b\(([a-z|]+)\)\\b$/.exec(p.match);
      if (!m) throw new Error(`repository.keywords pattern is not \\b(a|b)\\b: ${p.match}`);
      words.push(...m[1].split('|'));
    }
    return words;
  },
  'editors/vim/syntax/psg.vim': (t) => {
    const words = [];
    for (const line of between(t, 'syntax/psg.vim').split('\n')) {
      const parts = line.trim().split(/\s+/);
      if (!/^syn(tax)?$/.test(parts[0]) || parts[1] !== 'keyword') continue;
      words.push(...parts.slice(3).filter((w) => /^[a-z]+$/.test(w) && !VIM_OPTIONS.has(w)));
    }
    return words;
  },
  'editors/tree-sitter-psg/grammar.js': (t) =>
    [...between(t, 'grammar.js').matchAll(/'([a-z]+)'/g)].map((m) => m[1]),
  'editors/tree-sitter-psg/queries/highlights.scm': (t) =>
    [...between(t, 'highlights.scm').matchAll(/"([a-z]+)"/g)].map((m) => m[1]),
};

let passed = 0;
let failed = 0;
const sets = {};
for (const [file, extract] of Object.entries(extractors)) {
  try {
    sets[file] = new Set(extract(read(file)));
    if (sets[file].size === 0) throw new Error('no keywords found');
  } catch (e) {
    failed++;
    console.log(`FAILED  keywords ${file}\n        ${e.message}`);
  }
}
const reference = sets['docs/language.md'];
if (reference) {
  for (const [file, set] of Object.entries(sets)) {
    if (file === 'docs/language.md') continue;
    const missing = [...reference].filter((w) => !set.has(w));
    const extra = [...set].filter((w) => !reference.has(w));
    if (missing.length || extra.length) {
      failed++;
      console.log(`FAILED  keywords ${file} = docs/language.md`);
      if (missing.length) console.log(`        missing: ${missing.join(' ')}`);
      if (extra.length) console.log(`        not keywords: ${extra.join(' ')}`);
    } else {
      passed++;
      console.log(`ok      keywords ${file} = docs/language.md (${set.size})`);
    }
  }
}
console.log(`keywords: ${passed} passed, ${failed} failed`);
process.exitCode = failed ? 1 : 0;
