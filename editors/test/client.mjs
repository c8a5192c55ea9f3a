// Tests of the VS Code extension's client (editors/vscode/extension.js) without VS
// Code: `vscode` and, where named, `vscode-languageclient/node` are stand-ins that
// record what the extension asks of them. Checks that it starts `psg lsp` for the
// `psg` language, honours `psg.path` and `psg.lsp.enabled`, stays a grammar (with a
// warning) when the server cannot start, and that the manifest keeps the TextMate
// grammar as the fallback. With editors/vscode/node_modules installed it also loads
// the real vscode-languageclient and checks the API the extension uses exists.
// Ends with `client: N passed, M failed`.
import assert from "node:assert/strict";
import fs from "node:fs";
import Module, { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const vscodeDir = path.resolve(here, "../vscode");
const extensionPath = path.join(vscodeDir, "extension.js");
const require = createRequire(import.meta.url);

let passed = 0;
let failed = 0;
async function test(name, body) {
  try {
    await body();
    passed += 1;
    console.log(`ok      ${name}`);
  } catch (error) {
    failed += 1;
    console.log(`FAILED  ${name}\n        ${String(error.stack || error).split("\n").join("\n        ")}`);
  }
}

// A stand-in for the `vscode` module: settings from `settings`, warnings recorded.
function fakeVscode(settings = {}) {
  const warnings = [];
  return {
    warnings,
    workspace: {
      getConfiguration: (section) => ({
        get: (key, fallback) => {
          const full = `${section}.${key}`;
          return full in settings ? settings[full] : fallback;
        },
      }),
    },
    window: { showWarningMessage: (message) => warnings.push(message) },
  };
}

// A stand-in for `vscode-languageclient/node` recording each client made.
function fakeLanguageClient({ failStart = false } = {}) {
  const clients = [];
  class LanguageClient {
    constructor(id, name, serverOptions, clientOptions) {
      Object.assign(this, { id, name, serverOptions, clientOptions, started: false, stopped: false });
      clients.push(this);
    }
    start() {
      this.started = true;
      return failStart ? Promise.reject(new Error("spawn psg ENOENT")) : Promise.resolve();
    }
    stop() {
      this.stopped = true;
      return Promise.resolve();
    }
  }
  return { clients, module: { LanguageClient, TransportKind: { stdio: 0, ipc: 1 } } };
}

// Loads a fresh copy of the extension with `stubs` in place of modules, and runs
// `body(extension)` while they are in place.
async function withExtension(stubs, body) {
  const original = Module._load;
  Module._load = function (request, ...rest) {
    if (Object.prototype.hasOwnProperty.call(stubs, request)) return stubs[request];
    return original.call(this, request, ...rest);
  };
  try {
    delete require.cache[require.resolve(extensionPath)];
    await body(require(extensionPath));
  } finally {
    Module._load = original;
  }
}

await test("activate starts `psg lsp` over stdio for the psg language", async () => {
  const vscode = fakeVscode();
  const lc = fakeLanguageClient();
  await withExtension({ vscode, "vscode-languageclient/node": lc.module }, async (extension) => {
    const context = { subscriptions: [] };
    await extension.activate(context);
    assert.equal(lc.clients.length, 1);
    const client = lc.clients[0];
    assert.equal(client.id, "psg");
    assert.deepEqual(client.serverOptions, { command: "psg", args: ["lsp"], transport: 0 });
    assert.ok(client.clientOptions.documentSelector.some((s) => s.language === "psg" && s.scheme === "file"));
    assert.ok(client.started);
    assert.equal(vscode.warnings.length, 0);
    assert.equal(context.subscriptions.length, 1);
    await extension.deactivate();
    assert.ok(client.stopped);
  });
});

await test("psg.path names the program", async () => {
  const lc = fakeLanguageClient();
  const vscode = fakeVscode({ "psg.path": "/opt/psg/bin/psg" });
  await withExtension({ vscode, "vscode-languageclient/node": lc.module }, async (extension) => {
    await extension.activate({ subscriptions: [] });
    assert.equal(lc.clients[0].serverOptions.command, "/opt/psg/bin/psg");
  });
});

await test("psg.lsp.enabled = false starts no server", async () => {
  const lc = fakeLanguageClient();
  const vscode = fakeVscode({ "psg.lsp.enabled": false });
  await withExtension({ vscode, "vscode-languageclient/node": lc.module }, async (extension) => {
    await extension.activate({ subscriptions: [] });
    assert.equal(lc.clients.length, 0);
    assert.equal(extension.deactivate(), undefined);
  });
});

await test("a server that cannot start leaves a warning and the grammar", async () => {
  const lc = fakeLanguageClient({ failStart: true });
  const vscode = fakeVscode();
  await withExtension({ vscode, "vscode-languageclient/node": lc.module }, async (extension) => {
    await extension.activate({ subscriptions: [] });
    assert.equal(vscode.warnings.length, 1);
    assert.match(vscode.warnings[0], /cannot start `psg lsp`.*only syntax highlighting/);
    assert.equal(extension.deactivate(), undefined);
  });
});

await test("the manifest activates on psg files and keeps the TextMate grammar", async () => {
  const manifest = JSON.parse(fs.readFileSync(path.join(vscodeDir, "package.json"), "utf8"));
  assert.equal(manifest.main, "./extension.js");
  assert.ok(manifest.activationEvents.includes("onLanguage:psg"));
  assert.ok(manifest.dependencies["vscode-languageclient"]);
  const grammar = manifest.contributes.grammars.find((g) => g.language === "psg");
  assert.ok(grammar && fs.existsSync(path.join(vscodeDir, grammar.path)));
  assert.equal(manifest.contributes.configuration.properties["psg.path"].default, "psg");
});

const installed = path.join(vscodeDir, "node_modules", "vscode-languageclient");
if (fs.existsSync(installed)) {
  await test("the installed vscode-languageclient has the API the extension uses", async () => {
    // Anything the library reads from `vscode` at load time is a harmless stand-in.
    const anything = new Proxy(function () {}, { get: (target, key) => (key === "then" ? undefined : anything), construct: () => anything, apply: () => anything });
    await withExtension({ vscode: anything }, async () => {
      const lc = require(path.join(installed, "node"));
      assert.equal(typeof lc.LanguageClient, "function");
      assert.equal(lc.TransportKind.stdio, 0);
    });
  });
} else {
  console.log("skip    the installed vscode-languageclient (run npm ci in editors/vscode)");
}

console.log(`client: ${passed} passed, ${failed} failed`);
process.exitCode = failed === 0 ? 0 : 1;
