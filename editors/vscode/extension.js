// The psg extension: starts the language server `psg lsp` for .psg files through
// vscode-languageclient (diagnostics, hover, go to definition, references, rename,
// formatting, quick fixes, the outline, semantic tokens, completion). The TextMate
// grammar (syntaxes/psg.tmLanguage.json) is contributed statically, so highlighting
// works without the server: when psg is not installed, or `psg.lsp.enabled` is off,
// the extension says so once and stays a grammar.
"use strict";

const vscode = require("vscode");

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration("psg");
  if (!config.get("lsp.enabled", true)) {
    return undefined;
  }
  const command = config.get("path", "psg") || "psg";
  let languageClient;
  try {
    languageClient = require("vscode-languageclient/node");
  } catch (error) {
    vscode.window.showWarningMessage(
      `psg: vscode-languageclient is missing (run \`npm install\` in the extension folder); only syntax highlighting is active. (${error.message})`,
    );
    return undefined;
  }
  const serverOptions = { command, args: ["lsp"], transport: languageClient.TransportKind.stdio };
  const clientOptions = {
    documentSelector: [
      { scheme: "file", language: "psg" },
      { scheme: "untitled", language: "psg" },
    ],
  };
  client = new languageClient.LanguageClient("psg", "psg language server", serverOptions, clientOptions);
  const started = client.start();
  context.subscriptions.push({ dispose: () => (client ? client.stop() : undefined) });
  return Promise.resolve(started).catch((error) => {
    client = undefined;
    vscode.window.showWarningMessage(
      `psg: cannot start \`${command} lsp\` (${error && error.message ? error.message : error}); only syntax highlighting is active. Install psg (cargo install --path .) or set "psg.path".`,
    );
  });
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
