//! `psg lsp` driven over JSON-RPC, as an editor drives it: the built binary is started,
//! and each test speaks the protocol over its standard input and output (initialize,
//! open, change, the requests, shutdown and exit). The last test lets Neovim's own
//! client (headless) talk to it.

use std::io::{BufRead, BufReader, Read, Write};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

use serde_json::{json, Value};

use super::root;

/// A model with two undeclared names: `rigt` (did you mean `right`?) and `velocity`.
const BAD: &str = "\
game robot

enum Move { right, left }

input x: real
output u: Move

observe x always

define far = x >= 9

init x == 0 && u == rigt

environment {
  when u == right: x' == x + 1
  when u == left: x' == x - 1
}

always not far || velocity > 2
";

const URI: &str = "file:///tmp/psg-lsp-test/robot.psg";

/// How long any one answer may take.
const PATIENCE: Duration = Duration::from_secs(30);

struct Client {
    child: Child,
    stdin: Option<ChildStdin>,
    messages: Receiver<Value>,
    /// Notifications read while waiting for a response.
    pending: Vec<Value>,
    next_id: i64,
}

impl Client {
    /// Starts `psg lsp` and completes the initialize handshake; returns the server's
    /// capabilities too.
    fn start() -> (Client, Value) {
        let mut child = Command::new(env!("CARGO_BIN_EXE_psg"))
            .arg("lsp")
            .current_dir(root())
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap_or_else(|error| panic!("cannot start psg lsp: {error}"));
        let stdin = child.stdin.take();
        let stdout = child.stdout.take().unwrap_or_else(|| panic!("no stdout"));
        let (sender, messages) = channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            loop {
                let mut length = None;
                loop {
                    let mut line = String::new();
                    if reader.read_line(&mut line).unwrap_or(0) == 0 {
                        return;
                    }
                    let line = line.trim_end();
                    if line.is_empty() {
                        break;
                    }
                    if let Some(value) = line.strip_prefix("Content-Length: ") {
                        length = value.parse::<usize>().ok();
                    }
                }
                let mut body = vec![0; length.unwrap_or(0)];
                if reader.read_exact(&mut body).is_err() {
                    return;
                }
                let Ok(value) = serde_json::from_slice::<Value>(&body) else { return };
                if sender.send(value).is_err() {
                    return;
                }
            }
        });
        let mut client = Client { child, stdin, messages, pending: Vec::new(), next_id: 1 };
        let initialized =
            client.request("initialize", json!({ "processId": null, "rootUri": null, "capabilities": {} }));
        client.notify("initialized", json!({}));
        (client, initialized["capabilities"].clone())
    }

    fn send(&mut self, message: &Value) {
        let body = message.to_string();
        let stdin = self.stdin.as_mut().unwrap_or_else(|| panic!("stdin closed"));
        write!(stdin, "Content-Length: {}\r\n\r\n{body}", body.len()).unwrap_or_else(|e| panic!("write: {e}"));
        stdin.flush().unwrap_or_else(|e| panic!("flush: {e}"));
    }

    /// Bytes as they are, framing included.
    fn send_raw(&mut self, bytes: &[u8]) {
        let stdin = self.stdin.as_mut().unwrap_or_else(|| panic!("stdin closed"));
        stdin.write_all(bytes).unwrap_or_else(|e| panic!("write: {e}"));
        stdin.flush().unwrap_or_else(|e| panic!("flush: {e}"));
    }

    fn notify(&mut self, method: &str, params: Value) {
        self.send(&json!({ "jsonrpc": "2.0", "method": method, "params": params }));
    }

    fn next(&mut self) -> Value {
        self.messages.recv_timeout(PATIENCE).unwrap_or_else(|_| panic!("psg lsp did not answer in time"))
    }

    /// Sends a request and returns the whole response (with `result` or `error`).
    fn call(&mut self, method: &str, params: Value) -> Value {
        let id = self.next_id;
        self.next_id += 1;
        self.send(&json!({ "jsonrpc": "2.0", "id": id, "method": method, "params": params }));
        loop {
            let message = self.next();
            if message["id"] == json!(id) && message.get("method").is_none() {
                return message;
            }
            self.pending.push(message);
        }
    }

    fn request(&mut self, method: &str, params: Value) -> Value {
        let response = self.call(method, params);
        assert!(response.get("error").is_none(), "{method} failed: {response}");
        response["result"].clone()
    }

    /// The next notification with `method` (in the order they came).
    fn notification(&mut self, method: &str) -> Value {
        if let Some(index) = self.pending.iter().position(|message| message["method"] == method) {
            return self.pending.remove(index)["params"].clone();
        }
        loop {
            let message = self.next();
            if message["method"] == method {
                return message["params"].clone();
            }
            self.pending.push(message);
        }
    }

    fn open(&mut self, text: &str) -> Value {
        self.notify(
            "textDocument/didOpen",
            json!({ "textDocument": { "uri": URI, "languageId": "psg", "version": 1, "text": text } }),
        );
        self.notification("textDocument/publishDiagnostics")
    }

    fn change(&mut self, version: i64, text: &str) -> Value {
        self.notify(
            "textDocument/didChange",
            json!({ "textDocument": { "uri": URI, "version": version }, "contentChanges": [{ "text": text }] }),
        );
        self.notification("textDocument/publishDiagnostics")
    }

    /// shutdown, then exit: the server must end with status 0.
    fn finish(mut self) {
        let result = self.request("shutdown", Value::Null);
        assert_eq!(result, Value::Null);
        self.notify("exit", Value::Null);
        drop(self.stdin.take());
        let status = self.child.wait().unwrap_or_else(|e| panic!("wait: {e}"));
        assert!(status.success(), "psg lsp ended with {status}");
    }
}

impl Drop for Client {
    fn drop(&mut self) {
        // A failed test must not leave the server running.
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// The position (line, UTF-16 column; ASCII here) of the `nth` occurrence of `needle`,
/// plus `offset` characters.
fn position_of(text: &str, needle: &str, nth: usize, offset: usize) -> Value {
    let at = text.match_indices(needle).nth(nth).unwrap_or_else(|| panic!("no {needle} #{nth}")).0 + offset;
    let line = text[..at].matches('\n').count();
    let column = at - text[..at].rfind('\n').map_or(0, |i| i + 1);
    json!({ "line": line, "character": column })
}

fn at(text: &str, needle: &str, nth: usize) -> Value {
    json!({ "textDocument": { "uri": URI }, "position": position_of(text, needle, nth, 1) })
}

fn offset_of(text: &str, position: &Value) -> usize {
    let line = position["line"].as_u64().unwrap_or(0) as usize;
    let character = position["character"].as_u64().unwrap_or(0) as usize;
    let start: usize = text.split_inclusive('\n').take(line).map(str::len).sum();
    start + character
}

/// Applies text edits (ASCII text) the way an editor does: from the last to the first.
fn apply(text: &str, edits: &[Value]) -> String {
    let mut edits: Vec<(usize, usize, String)> = edits
        .iter()
        .map(|edit| {
            let start = offset_of(text, &edit["range"]["start"]);
            let end = offset_of(text, &edit["range"]["end"]);
            (start, end, edit["newText"].as_str().unwrap_or("").to_string())
        })
        .collect();
    edits.sort_by_key(|(start, _, _)| std::cmp::Reverse(*start));
    let mut out = text.to_string();
    for (start, end, new) in edits {
        out.replace_range(start..end.min(out.len()), &new);
    }
    out
}

fn codes(diagnostics: &Value) -> Vec<String> {
    diagnostics["diagnostics"]
        .as_array()
        .map(|all| all.iter().map(|d| d["code"].as_str().unwrap_or("").to_string()).collect())
        .unwrap_or_default()
}

#[test]
fn lsp_publishes_diagnostics_on_open_and_change_and_shuts_down() {
    let (mut client, capabilities) = Client::start();
    for capability in [
        "hoverProvider",
        "definitionProvider",
        "referencesProvider",
        "renameProvider",
        "documentSymbolProvider",
        "documentFormattingProvider",
        "codeActionProvider",
        "completionProvider",
        "semanticTokensProvider",
    ] {
        assert!(capabilities.get(capability).is_some(), "no {capability} in {capabilities}");
    }
    let published = client.open(BAD);
    assert_eq!(published["uri"], URI);
    assert_eq!(codes(&published), ["E0102", "E0102"], "{published}");
    let first = &published["diagnostics"][0];
    assert_eq!(first["range"]["start"], position_of(BAD, "rigt", 0, 0));
    assert_eq!(first["range"]["end"], position_of(BAD, "rigt", 0, 4));
    assert_eq!(first["severity"], 1);
    assert_eq!(first["source"], "psg");
    let message = first["message"].as_str().unwrap_or("");
    assert!(message.contains("`rigt` is not declared") && message.contains("did you mean `right`?"), "{message}");

    // Fixing one name leaves the other; a change that primes an output adds E0106.
    let fixed = BAD.replace("rigt", "right");
    let published = client.change(2, &fixed);
    assert_eq!(codes(&published), ["E0102"], "{published}");
    assert_eq!(published["version"], 2);
    let good = fixed.replace("|| velocity > 2", "");
    assert_eq!(codes(&client.change(3, &good)), Vec::<String>::new());
    let primed = good.replace("x' == x + 1", "x' == x + 1 && u' == left");
    let published = client.change(4, &primed);
    assert_eq!(codes(&published), ["E0106"], "{published}");
    client.finish();
}

#[test]
fn lsp_related_spans_become_related_information() {
    let (mut client, _) = Client::start();
    // E0101: a name declared twice points at the first declaration too.
    let twice = BAD
        .replace("rigt", "right")
        .replace("|| velocity > 2", "")
        .replace("output u: Move", "output u: Move\ninput u: real");
    let published = client.open(&twice);
    let diagnostic = published["diagnostics"]
        .as_array()
        .and_then(|all| all.iter().find(|d| d["code"] == "E0101"))
        .cloned()
        .unwrap_or_else(|| panic!("no E0101 in {published}"));
    let related = &diagnostic["relatedInformation"][0];
    assert_eq!(related["location"]["uri"], URI, "{diagnostic}");
    assert_eq!(related["location"]["range"]["start"], position_of(&twice, "u: Move", 0, 0), "{diagnostic}");
    client.finish();
}

#[test]
fn lsp_hover_shows_declarations_definitions_and_sensor_lines() {
    let (mut client, _) = Client::start();
    client.open(BAD);
    let hover = client.request("textDocument/hover", at(BAD, "far ||", 0));
    let value = hover["contents"]["value"].as_str().unwrap_or("");
    assert!(value.contains("define far = x >= 9"), "{hover}");
    let hover = client.request("textDocument/hover", at(BAD, "x + 1", 0));
    let value = hover["contents"]["value"].as_str().unwrap_or("");
    assert!(value.contains("input x: real") && value.contains("observe x always"), "{hover}");
    let hover = client.request("textDocument/hover", at(BAD, "x'", 0));
    let value = hover["contents"]["value"].as_str().unwrap_or("");
    assert!(value.contains("next value of `x`"), "{hover}");
    let hover = client.request("textDocument/hover", at(BAD, "u == left", 0));
    let value = hover["contents"]["value"].as_str().unwrap_or("");
    assert!(value.contains("output u: Move") && value.contains("values: right, left"), "{hover}");
    let hover = client.request("textDocument/hover", at(BAD, "left:", 0));
    let value = hover["contents"]["value"].as_str().unwrap_or("");
    assert!(value.contains("value of enum `Move`"), "{hover}");
    // Nothing to say about a keyword.
    assert_eq!(client.request("textDocument/hover", at(BAD, "environment", 0)), Value::Null);
    client.finish();
}

#[test]
fn lsp_definition_and_references() {
    let (mut client, _) = Client::start();
    client.open(BAD);
    let location = client.request("textDocument/definition", at(BAD, "far ||", 0));
    assert_eq!(location["uri"], URI);
    assert_eq!(location["range"]["start"], position_of(BAD, "far", 0, 0), "{location}");
    let location = client.request("textDocument/definition", at(BAD, "right:", 0));
    assert_eq!(location["range"]["start"], position_of(BAD, "right", 0, 0), "{location}");

    let mut params = at(BAD, "x >= 9", 0);
    params["context"] = json!({ "includeDeclaration": true });
    let references = client.request("textDocument/references", params.clone());
    // input x, observe x, far's x, init, and two in each branch (x' and x).
    assert_eq!(references.as_array().map(Vec::len), Some(8), "{references}");
    params["context"] = json!({ "includeDeclaration": false });
    let references = client.request("textDocument/references", params);
    assert_eq!(references.as_array().map(Vec::len), Some(7), "{references}");
    client.finish();
}

#[test]
fn lsp_rename_edits_names_enum_values_and_definitions() {
    let (mut client, _) = Client::start();
    let text = BAD.replace("rigt", "right");
    client.open(&text);
    let mut params = at(&text, "right:", 0);
    params["newName"] = json!("east");
    let edit = client.request("textDocument/rename", params);
    let edits = edit["changes"][URI].as_array().cloned().unwrap_or_default();
    let renamed = apply(&text, &edits);
    assert_eq!(renamed, text.replace("right", "east"));

    let mut params = at(&text, "far ||", 0);
    params["newName"] = json!("too_far");
    let edits = client.request("textDocument/rename", params)["changes"][URI].as_array().cloned().unwrap_or_default();
    assert_eq!(apply(&text, &edits), text.replace("far", "too_far"));

    let prepared = client.request("textDocument/prepareRename", at(&text, "x >= 9", 0));
    assert_eq!(prepared["placeholder"], "x", "{prepared}");

    // A reserved word or a name already declared is refused, with the reason.
    let mut params = at(&text, "x >= 9", 0);
    params["newName"] = json!("when");
    let refused = client.call("textDocument/rename", params.clone());
    assert!(refused["error"]["message"].as_str().unwrap_or("").contains("reserved"), "{refused}");
    params["newName"] = json!("u");
    let refused = client.call("textDocument/rename", params);
    assert!(refused["error"]["message"].as_str().unwrap_or("").contains("already declared"), "{refused}");
    client.finish();
}

#[test]
fn lsp_formatting_is_psg_fmt() {
    let (mut client, _) = Client::start();
    let messy = "game   g\nenum Move {right,left}\ninput x:real\noutput u:Move\nobserve x always\ninit x==0&&u==right\nenvironment { when u==right: x'==x+1 }\nalways not x>=9\n";
    client.open(messy);
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": URI }, "options": { "tabSize": 2, "insertSpaces": true } }),
    );
    let edits = edits.as_array().cloned().unwrap_or_default();
    let formatted = apply(messy, &edits);
    assert_eq!(Ok(formatted.clone()), psg::syntax::format::format_source(messy));
    // Formatted text needs no edit; a file with syntax errors is left alone (null).
    client.change(2, &formatted);
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": URI }, "options": { "tabSize": 2, "insertSpaces": true } }),
    );
    assert_eq!(edits, json!([]));
    client.change(3, "game g\ninit x ==\n");
    let edits = client.request(
        "textDocument/formatting",
        json!({ "textDocument": { "uri": URI }, "options": { "tabSize": 2, "insertSpaces": true } }),
    );
    assert_eq!(edits, Value::Null);
    client.finish();
}

#[test]
fn lsp_quick_fix_applies_the_suggestion() {
    let (mut client, _) = Client::start();
    let published = client.open(BAD);
    let diagnostic = published["diagnostics"][0].clone();
    let params = json!({
        "textDocument": { "uri": URI },
        "range": diagnostic["range"],
        "context": { "diagnostics": [diagnostic] },
    });
    let actions = client.request("textDocument/codeAction", params);
    let action = &actions[0];
    assert_eq!(action["kind"], "quickfix", "{actions}");
    assert_eq!(action["title"], "Replace `rigt` with `right`");
    let edits = action["edit"]["changes"][URI].as_array().cloned().unwrap_or_default();
    let fixed = apply(BAD, &edits);
    assert_eq!(fixed, BAD.replace("rigt", "right"));
    // Applied, the fixed name's error is gone; `velocity` has no suggestion, so no fix.
    let published = client.change(2, &fixed);
    assert_eq!(codes(&published), ["E0102"]);
    let velocity = published["diagnostics"][0].clone();
    let params =
        json!({ "textDocument": { "uri": URI }, "range": velocity["range"], "context": { "diagnostics": [velocity] } });
    assert_eq!(client.request("textDocument/codeAction", params), json!([]));

    // An update that primes nothing gets its prime inserted (W0105).
    let unprimed = fixed.replace("|| velocity > 2", "").replace("x' == x - 1", "x == x - 1");
    let published = client.change(3, &unprimed);
    let warning = published["diagnostics"]
        .as_array()
        .and_then(|all| all.iter().find(|d| d["code"] == "W0105"))
        .cloned()
        .unwrap_or_else(|| panic!("no W0105 in {published}"));
    let params =
        json!({ "textDocument": { "uri": URI }, "range": warning["range"], "context": { "diagnostics": [warning] } });
    let actions = client.request("textDocument/codeAction", params);
    let edits = actions[0]["edit"]["changes"][URI].as_array().cloned().unwrap_or_default();
    assert_eq!(apply(&unprimed, &edits), unprimed.replace("x == x - 1", "x' == x - 1"), "{actions}");
    client.finish();
}

#[test]
fn lsp_document_symbols_and_semantic_tokens() {
    let (mut client, _) = Client::start();
    client.open(BAD);
    let symbols = client.request("textDocument/documentSymbol", json!({ "textDocument": { "uri": URI } }));
    let names: Vec<&str> =
        symbols.as_array().map(|all| all.iter().filter_map(|s| s["name"].as_str()).collect()).unwrap_or_default();
    assert_eq!(names, ["robot", "Move", "x", "u", "observe x", "far", "init", "environment", "always not"]);
    let values: Vec<&str> = symbols[1]["children"]
        .as_array()
        .map(|all| all.iter().filter_map(|s| s["name"].as_str()).collect())
        .unwrap_or_default();
    assert_eq!(values, ["right", "left"]);
    assert_eq!(symbols[7]["children"].as_array().map(Vec::len), Some(2), "two environment branches");
    assert_eq!(symbols[2]["detail"], "input real");

    let tokens = client.request("textDocument/semanticTokens/full", json!({ "textDocument": { "uri": URI } }));
    let data: Vec<u64> =
        tokens["data"].as_array().map(|all| all.iter().filter_map(Value::as_u64).collect()).unwrap_or_default();
    assert_eq!(data.len() % 5, 0);
    // The first tokens: `game` (keyword 0) then `robot` (namespace 8, a declaration).
    assert_eq!(&data[..10], [0, 0, 4, 0, 0, 0, 5, 5, 8, 1]);
    client.finish();
}

#[test]
fn lsp_completion_knows_where_it_is() {
    let (mut client, _) = Client::start();
    let text = BAD.replace("init x == 0 && u == rigt", "init x == 0 && u == ");
    client.open(&text);
    let labels = |result: &Value| -> Vec<String> {
        let mut items: Vec<(String, String)> = result
            .as_array()
            .map(|all| {
                all.iter()
                    .map(|i| {
                        (
                            i["sortText"].as_str().unwrap_or("").to_string(),
                            i["label"].as_str().unwrap_or("").to_string(),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default();
        items.sort();
        items.into_iter().map(|(_, label)| label).collect()
    };
    let position = json!({ "textDocument": { "uri": URI }, "position": position_of(&text, "u == \n", 0, 5) });
    let offered = labels(&client.request("textDocument/completion", position));
    assert_eq!(&offered[..2], ["right", "left"], "{offered:?}");
    assert!(!offered.iter().any(|label| label.ends_with('\'')), "no primes in init: {offered:?}");
    // In an update, primed inputs are offered.
    let position = json!({ "textDocument": { "uri": URI }, "position": position_of(&text, "x' == x + 1", 0, 6) });
    let offered = labels(&client.request("textDocument/completion", position));
    assert!(offered.contains(&"x'".to_string()), "{offered:?}");
    client.finish();
}

/// Neovim's own LSP client, headless: it opens the bad model through
/// `editors/nvim/psg.lua` and writes down the diagnostics psg published.
const NVIM_SCRIPT: &str = r#"
local out = os.getenv("PSG_NVIM_OUT")
local psg = dofile(os.getenv("PSG_NVIM_PLUGIN"))
psg.setup({ cmd = { os.getenv("PSG_BIN"), "lsp" } })
vim.cmd("edit " .. vim.fn.fnameescape(os.getenv("PSG_NVIM_MODEL")))
local bufnr = vim.api.nvim_get_current_buf()
local arrived = vim.wait(30000, function() return #vim.diagnostic.get(bufnr) >= 2 end, 50)
local lines = {}
if not arrived then
  table.insert(lines, "timeout: filetype=" .. vim.bo.filetype .. " clients=" .. #vim.lsp.buf_get_clients(bufnr))
end
local diagnostics = vim.diagnostic.get(bufnr)
table.sort(diagnostics, function(a, b) return a.lnum < b.lnum end)
for _, d in ipairs(diagnostics) do
  local first = d.message:gsub("\n.*", "")
  table.insert(lines, string.format("%s %d:%d %s", tostring(d.code), d.lnum, d.col, first))
end
vim.fn.writefile(lines, out)
vim.cmd("qa!")
"#;

#[test]
fn neovim_headless_shows_the_diagnostics_psg_sends() {
    let nvim_found = Command::new("nvim").arg("--version").stdout(Stdio::null()).stderr(Stdio::null()).status();
    if !nvim_found.is_ok_and(|status| status.success()) {
        eprintln!("SKIPPED neovim_headless_shows_the_diagnostics_psg_sends: nvim is not installed (scripts/setup.sh installs Debian's neovim)");
        return;
    }
    let dir = std::env::temp_dir().join(format!("psg-lsp-nvim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let model = dir.join("robot.psg");
    let script = dir.join("test.lua");
    let out = dir.join("diagnostics.txt");
    std::fs::write(&model, BAD).unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(&script, NVIM_SCRIPT).unwrap_or_else(|e| panic!("{e}"));
    let mut child = Command::new("nvim")
        .args(["--headless", "-u", "NONE", "-i", "NONE", "-n", "-c"])
        .arg(format!("luafile {}", script.display()))
        .env("PSG_NVIM_OUT", &out)
        .env("PSG_NVIM_PLUGIN", root().join("editors/nvim/psg.lua"))
        .env("PSG_NVIM_MODEL", &model)
        .env("PSG_BIN", env!("CARGO_BIN_EXE_psg"))
        .current_dir(&dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start nvim: {e}"));
    let started = std::time::Instant::now();
    while matches!(child.try_wait(), Ok(None)) && started.elapsed() < Duration::from_secs(90) {
        std::thread::sleep(Duration::from_millis(100));
    }
    if matches!(child.try_wait(), Ok(None)) {
        let _ = child.kill();
        let _ = child.wait();
        panic!("nvim did not finish in 90 s");
    }
    let written = std::fs::read_to_string(&out).unwrap_or_else(|e| panic!("nvim wrote no {}: {e}", out.display()));
    let _ = std::fs::remove_dir_all(&dir);
    let line = |needle: &str| {
        let position = position_of(BAD, needle, 0, 0);
        format!("E0102 {}:{} `{needle}` is not declared", position["line"], position["character"])
    };
    let lines: Vec<&str> = written.lines().collect();
    assert_eq!(lines.len(), 2, "{written}");
    assert!(lines[0].starts_with(&line("rigt")), "{written}");
    assert!(lines[1].starts_with(&line("velocity")), "{written}");
}

/// On every example, without the server: every name has a hover and a definition,
/// and renaming each declaration to a fresh name leaves a model with the same
/// diagnostics (no occurrence was missed) whose lowered game is the original's with
/// the name replaced; semantic tokens and the outline are produced too.
#[test]
fn lsp_features_hold_on_every_example() {
    use psg::lsp::features::{self, Document};
    let uri: lsp_types::Uri = URI.parse().unwrap_or_else(|e| panic!("{e:?}"));
    let mut examples = super::files_under("examples", "psg");
    examples.extend(super::files_under("tests/ui", "psg"));
    assert!(examples.len() > 20, "{examples:?}");
    for path in examples {
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let document = Document::new(&text, 1);
        let name = super::relative(&path);
        let codes = |d: &Document| d.analysis.diagnostics.iter().map(|d| d.code).collect::<Vec<_>>();
        let _ = features::semantic_tokens(&document);
        let _ = features::document_symbols(&document);
        let _ = features::completion(&document, text.len());
        for occurrence in &document.analysis.occurrences {
            let at = occurrence.span.start;
            assert!(features::hover(&document, at).is_some(), "{name}: no hover at {at}");
            assert!(features::definition(&document, &uri, at).is_some(), "{name}: no definition at {at}");
        }
        if document.analysis.diagnostics.iter().any(|d| d.is_error()) {
            continue;
        }
        for decl in &document.analysis.decls {
            // Two enums' shared value names: the IR comparison below cannot tell them apart.
            if document.analysis.decls.iter().filter(|other| other.name == decl.name).count() > 1 {
                continue;
            }
            // A noisy sensor's reading has no name in the text; it follows its value's.
            if matches!(decl.kind, psg::lsp::analysis::DeclKind::Reading { .. }) {
                continue;
            }
            let fresh = format!("{}_renamed", decl.name);
            let edit = features::rename(&document, &uri, decl.span.start, &fresh)
                .unwrap_or_else(|e| panic!("{name}: cannot rename {}: {e}", decl.name));
            let edits: Vec<Value> = edit
                .changes
                .as_ref()
                .and_then(|c| c.get(&uri))
                .into_iter()
                .flatten()
                .map(|e| serde_json::to_value(e).unwrap_or(Value::Null))
                .collect();
            let renamed = apply(&text, &edits);
            let after = Document::new(&renamed, 2);
            assert_eq!(codes(&after), codes(&document), "{name}: renaming {} to {fresh}", decl.name);
            let ir = |source: &str| {
                let (_, checked) = psg::check::check_source(source);
                checked.game.map(|game| psg::ir::print_game(&game)).unwrap_or_default()
            };
            let expected = ir(&text)
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                // A noisy sensor's reading is named after its value, and follows it.
                .map(|w| {
                    if w == decl.name {
                        fresh.clone()
                    } else if w == format!("{}_reading", decl.name) {
                        format!("{fresh}_reading")
                    } else {
                        w.to_string()
                    }
                })
                .collect::<Vec<_>>();
            let got = ir(&renamed)
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .map(str::to_string)
                .collect::<Vec<_>>();
            // A definition or constant is inlined, so its name is not in the IR at all.
            assert_eq!(got, expected, "{name}: the IR after renaming {} differs", decl.name);
        }
    }
}

/// The "solve" code lens: the command answers at once, the verdict arrives later as a
/// message (the engine runs in the background), and the lens then shows it; a model
/// with errors has no lens.
#[test]
fn lsp_solve_code_lens_runs_in_the_background() {
    let (mut client, capabilities) = Client::start();
    assert_eq!(capabilities["executeCommandProvider"]["commands"], json!(["psg.solve"]));
    client.open(BAD);
    let lenses = client.request("textDocument/codeLens", json!({ "textDocument": { "uri": URI } }));
    assert_eq!(lenses, json!([]), "a model with errors cannot be solved");
    client.change(2, super::BLIND);
    let lenses = client.request("textDocument/codeLens", json!({ "textDocument": { "uri": URI } }));
    let command = lenses[0]["command"].clone();
    assert_eq!(command["command"], "psg.solve", "{lenses}");
    assert_eq!(lenses[0]["range"]["start"], json!({ "line": 0, "character": 0 }));
    let answer = client
        .request("workspace/executeCommand", json!({ "command": "psg.solve", "arguments": command["arguments"] }));
    assert_eq!(answer, Value::Null);
    // The server answers other requests while it solves.
    let symbols = client.request("textDocument/documentSymbol", json!({ "textDocument": { "uri": URI } }));
    assert!(symbols.as_array().is_some_and(|all| !all.is_empty()));
    let shown = client.notification("window/showMessage");
    let message = shown["message"].as_str().unwrap_or("");
    assert!(message.starts_with("blind: unrealizable with these sensors"), "{shown}");
    let lenses = client.request("textDocument/codeLens", json!({ "textDocument": { "uri": URI } }));
    let title = lenses[0]["command"]["title"].as_str().unwrap_or("");
    assert!(title.contains("unrealizable"), "{lenses}");
    // A solve that an edit overtakes is cancelled, and shutdown does not wait for it.
    client.request("workspace/executeCommand", json!({ "command": "psg.solve", "arguments": command["arguments"] }));
    client.change(3, super::BLIND);
    client.finish();
}

/// A model with accents and emoji in its comments and a stray `é` in a formula, with
/// CRLF line ends: every position of it is asked every request that takes one.
const UNICODE_CRLF: &str = "game g // café 😀 note\r\n\r\nenum Move { right, left } // ünïcode\r\ninput x: real // 😀😀\r\noutput u: Move\r\nobserve x always\r\ndefine far = x >= 9 // é\r\ninit x == 0 && u == right\r\nenvironment {\r\n  when u == right: x' == x + 1 // 𝑥'\r\n  when u == left: x' == x - é1\r\n}\r\nalways not far\r\n";

#[test]
fn lsp_every_request_at_every_position_of_a_document_with_accents_emoji_and_crlf() {
    let (mut client, _) = Client::start();
    client.open(UNICODE_CRLF);
    let document = json!({ "uri": URI });
    let mut asked = 0;
    let mut check = |client: &mut Client, method: &str, params: Value| {
        let response = client.call(method, params.clone());
        if let Some(error) = response.get("error") {
            // A rename may be refused (there is no name here); nothing may break.
            assert_ne!(error["code"], -32603, "{method} {params}: {response}");
            assert_eq!(method, "textDocument/rename", "{method} {params}: {response}");
        }
        asked += 1;
        response
    };
    for method in [
        "textDocument/documentSymbol",
        "textDocument/semanticTokens/full",
        "textDocument/formatting",
        "textDocument/codeLens",
    ] {
        check(
            &mut client,
            method,
            json!({ "textDocument": document, "options": { "tabSize": 2, "insertSpaces": true } }),
        );
    }
    for (line, text) in UNICODE_CRLF.split('\n').enumerate() {
        // One past the line's end (the `\r` counted) too: clients send such columns.
        let units = text.encode_utf16().count() + 1;
        for character in 0..=units {
            let position = json!({ "line": line, "character": character });
            let at = json!({ "textDocument": document, "position": position });
            for method in ["textDocument/hover", "textDocument/definition", "textDocument/prepareRename"] {
                check(&mut client, method, at.clone());
            }
            let references =
                json!({ "textDocument": document, "position": position, "context": { "includeDeclaration": true } });
            check(&mut client, "textDocument/references", references);
            let rename = json!({ "textDocument": document, "position": position, "newName": "renamed" });
            check(&mut client, "textDocument/rename", rename);
            let completion = check(&mut client, "textDocument/completion", at.clone());
            // Every edit a completion offers starts on the line asked and not after it.
            for item in completion["result"].as_array().into_iter().flatten() {
                let range = &item["textEdit"]["range"];
                if range.is_object() {
                    assert_eq!(range["start"]["line"], line, "{item}");
                    assert!(range["start"]["character"].as_u64() <= range["end"]["character"].as_u64(), "{item}");
                }
            }
            let range = json!({ "start": position, "end": position });
            let actions = json!({ "textDocument": document, "range": range, "context": { "diagnostics": [] } });
            check(&mut client, "textDocument/codeAction", actions);
        }
    }
    assert!(asked > 1500, "{asked} requests");
    client.finish();
}

/// A message over the size limit is skipped and answered with an error (its id is
/// null: it was never read); the server goes on serving.
#[test]
fn lsp_an_oversized_message_is_answered_with_an_error_and_the_server_goes_on() {
    let (mut client, _) = Client::start();
    let length = psg::lsp::transport::MAX_MESSAGE_BYTES + 1;
    {
        let stdin = client.stdin.as_mut().unwrap_or_else(|| panic!("stdin closed"));
        write!(stdin, "Content-Length: {length}\r\n\r\n").unwrap_or_else(|e| panic!("write: {e}"));
        let chunk = vec![b' '; 1 << 20];
        let mut left = length;
        while left > 0 {
            let n = left.min(chunk.len());
            stdin.write_all(&chunk[..n]).unwrap_or_else(|e| panic!("write: {e}"));
            left -= n;
        }
        stdin.flush().unwrap_or_else(|e| panic!("flush: {e}"));
    }
    let answer = client.next();
    assert_eq!(answer["id"], Value::Null, "{answer}");
    assert_eq!(answer["error"]["code"], -32600, "{answer}");
    let message = answer["error"]["message"].as_str().unwrap_or("");
    assert!(message.contains("over the limit"), "{answer}");
    // Not JSON: a parse error, and the session goes on.
    client.send_raw(b"Content-Length: 5\r\n\r\n{oops");
    assert_eq!(client.next()["error"]["code"], -32700);
    client.open(BAD);
    client.finish();
}

/// A header announcing a huge length followed by a short body and the end of the
/// input: psg reads what comes, never allocates what is announced, and ends with the
/// protocol error's exit code 2 (it aborted with SIGABRT trying to allocate it).
#[test]
fn lsp_a_huge_announced_length_ends_with_exit_2_not_an_abort() {
    for length in ["99999999999999", "18446744073709551615", "60000000"] {
        let (mut client, _) = Client::start();
        client.send_raw(format!("Content-Length: {length}\r\n\r\n{{}}").as_bytes());
        drop(client.stdin.take());
        let status = client.child.wait().unwrap_or_else(|e| panic!("wait: {e}"));
        assert_eq!(status.code(), Some(2), "Content-Length {length}: {status}");
    }
}

/// A solve from the code lens that an edit overtakes, or that still runs at
/// `shutdown`, stops at once: the server exits soon after `exit` (it took 75 s while
/// the solve ran on), and an edit is answered while the old solve stops.
#[test]
fn lsp_shutdown_stops_a_running_lens_solve_promptly() {
    let slow = std::fs::read_to_string(root().join("examples/benchmarks/partial/cinderella-2.5-blind.psg"))
        .unwrap_or_else(|e| panic!("{e}"));
    let (mut client, _) = Client::start();
    client.open(&slow);
    let solve = json!({ "command": "psg.solve", "arguments": [URI] });
    client.request("workspace/executeCommand", solve.clone());
    std::thread::sleep(Duration::from_secs(2));
    // An edit cancels it; the next solve runs until shutdown.
    client.change(2, &slow);
    client.request("workspace/executeCommand", solve);
    std::thread::sleep(Duration::from_secs(2));
    let started = std::time::Instant::now();
    let result = client.request("shutdown", Value::Null);
    assert_eq!(result, Value::Null);
    client.notify("exit", Value::Null);
    drop(client.stdin.take());
    let status = client.child.wait().unwrap_or_else(|e| panic!("wait: {e}"));
    let took = started.elapsed();
    assert!(status.success(), "psg lsp ended with {status}");
    assert!(took < Duration::from_secs(15), "psg lsp took {took:?} to exit after shutdown");
    assert!(
        !client.pending.iter().any(|message| message["method"] == "window/showMessage"),
        "a cancelled solve reported: {:?}",
        client.pending
    );
}

/// A noisy sensor's reading (`observe t within δ` declares `t_reading`): its uses
/// have a hover and a definition (the `observe` line), renaming `t` renames them to
/// the new name's reading, and the reading itself cannot be renamed on its own.
#[test]
fn a_noisy_sensors_reading_follows_its_value() {
    use psg::lsp::features::{self, Document};
    let uri: lsp_types::Uri = URI.parse().unwrap_or_else(|e| panic!("{e:?}"));
    let text = std::fs::read_to_string(super::root().join("examples/noisy_thermostat.psg")).unwrap_or_default();
    let document = Document::new(&text, 1);
    let use_at = text.find("hint t_reading").map(|at| at + 5).expect("the example's hint reads the reading");
    let hover = features::hover(&document, use_at).expect("a hover on the reading");
    let hover = serde_json::to_string(&hover).unwrap_or_default();
    assert!(hover.contains("within 0.5"), "{hover}");
    assert!(features::definition(&document, &uri, use_at).is_some(), "no definition for the reading");
    let value_at = text.find("observe t within").map(|at| at + 8).expect("the observe line");
    let edit = features::rename(&document, &uri, value_at, "temp").unwrap_or_else(|e| panic!("{e}"));
    let edits = serde_json::to_string(&edit).unwrap_or_default();
    assert!(edits.contains("\"temp_reading\""), "the reading's use is not renamed: {edits}");
    let refused = features::rename(&document, &uri, use_at, "other").expect_err("a reading has no name of its own");
    assert!(refused.contains("rename `t`"), "{refused}");
}

#[test]
fn lsp_hover_explains_the_built_in_functions() {
    use psg::lsp::features::{self, Document};
    let text = BAD.replace("always not far", "always not abs(x - 4) >= max(1, min(x, 2))");
    assert!(text.contains("abs("), "the model changed: {text}");
    let document = Document::new(&text, 1);
    let hover_at = |needle: &str| {
        let at = text.find(needle).unwrap_or_else(|| panic!("{needle}")) + 1;
        let hover = features::hover(&document, at).unwrap_or_else(|| panic!("no hover on {needle}"));
        match hover.contents {
            lsp_types::HoverContents::Markup(markup) => markup.value,
            other => panic!("{other:?}"),
        }
    };
    assert!(hover_at("abs(").contains("absolute value"));
    assert!(hover_at("max(").contains("greatest"));
    assert!(hover_at("min(").contains("least"));
    // The argument `x` is still a name with its declaration.
    assert!(hover_at("x - 4").contains("input x: real"));
}
