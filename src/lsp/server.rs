//! The message loop: the initialize handshake, the open documents (kept whole: the
//! client sends the full text on every change), and the routing of requests to
//! [`super::features`].

use std::collections::HashMap;
use std::panic::{catch_unwind, AssertUnwindSafe};

use lsp_server::{Connection, ErrorCode, Message, Notification, Request, RequestId, Response};
use lsp_types::notification::{
    DidChangeTextDocument, DidCloseTextDocument, DidOpenTextDocument, Exit, Notification as _, PublishDiagnostics,
};
use lsp_types::request::{
    CodeActionRequest, CodeLensRequest, Completion, DocumentSymbolRequest, ExecuteCommand, Formatting, GotoDefinition,
    HoverRequest, PrepareRenameRequest, References, Rename, Request as _, SemanticTokensFullRequest,
};
use lsp_types::{
    CodeActionProviderCapability, CodeLensOptions, CompletionOptions, DocumentSymbolResponse, ExecuteCommandOptions,
    GotoDefinitionResponse, InitializeResult, OneOf, PrepareRenameResponse, PublishDiagnosticsParams, RenameOptions,
    SemanticTokens, SemanticTokensFullOptions, SemanticTokensOptions, SemanticTokensResult,
    SemanticTokensServerCapabilities, ServerCapabilities, ServerInfo, TextDocumentPositionParams,
    TextDocumentSyncCapability, TextDocumentSyncKind, Uri,
};
use serde::de::DeserializeOwned;
use serde_json::Value;

use super::features::{self, Document};
use super::solve::{self, Solves};

type Error = Box<dyn std::error::Error + Send + Sync>;

/// What the server offers.
pub fn capabilities() -> ServerCapabilities {
    ServerCapabilities {
        text_document_sync: Some(TextDocumentSyncCapability::Kind(TextDocumentSyncKind::FULL)),
        hover_provider: Some(lsp_types::HoverProviderCapability::Simple(true)),
        definition_provider: Some(OneOf::Left(true)),
        references_provider: Some(OneOf::Left(true)),
        rename_provider: Some(OneOf::Right(RenameOptions {
            prepare_provider: Some(true),
            work_done_progress_options: Default::default(),
        })),
        document_symbol_provider: Some(OneOf::Left(true)),
        document_formatting_provider: Some(OneOf::Left(true)),
        code_action_provider: Some(CodeActionProviderCapability::Simple(true)),
        completion_provider: Some(CompletionOptions {
            trigger_characters: Some(vec![".".to_string(), " ".to_string(), ":".to_string()]),
            ..CompletionOptions::default()
        }),
        semantic_tokens_provider: Some(SemanticTokensServerCapabilities::SemanticTokensOptions(
            SemanticTokensOptions {
                legend: features::legend(),
                full: Some(SemanticTokensFullOptions::Bool(true)),
                range: None,
                work_done_progress_options: Default::default(),
            },
        )),
        code_lens_provider: Some(CodeLensOptions { resolve_provider: Some(false) }),
        execute_command_provider: Some(ExecuteCommandOptions {
            commands: vec![solve::COMMAND.to_string()],
            work_done_progress_options: Default::default(),
        }),
        ..ServerCapabilities::default()
    }
}

/// Runs the server on `connection` until the client shuts it down (or the connection
/// closes).
pub fn serve(connection: &Connection) -> Result<(), Error> {
    let result = InitializeResult {
        capabilities: capabilities(),
        server_info: Some(ServerInfo { name: "psg".to_string(), version: Some(env!("CARGO_PKG_VERSION").to_string()) }),
    };
    let (id, _params) = connection.initialize_start()?;
    connection.initialize_finish(id, serde_json::to_value(result)?)?;
    let mut server = Server { documents: HashMap::new(), connection, solves: Solves::default() };
    let result = main_loop(connection, &mut server);
    // No solve may outlive the session (it holds a sender, which keeps the writer open).
    server.solves.cancel_all();
    result
}

fn main_loop(connection: &Connection, server: &mut Server<'_>) -> Result<(), Error> {
    for message in &connection.receiver {
        match message {
            Message::Request(request) => {
                if connection.handle_shutdown(&request)? {
                    return Ok(());
                }
                let id = request.id.clone();
                // A bug in a feature must cost one answer, not the session.
                let response = catch_unwind(AssertUnwindSafe(|| server.request(request))).unwrap_or_else(|_| {
                    Response::new_err(id, ErrorCode::InternalError as i32, "psg lsp: internal error".to_string())
                });
                connection.sender.send(Message::Response(response))?;
            }
            Message::Notification(notification) => {
                if notification.method == Exit::METHOD {
                    return Ok(());
                }
                let method = notification.method.clone();
                match catch_unwind(AssertUnwindSafe(|| server.notification(notification))) {
                    Ok(result) => result?,
                    Err(_) => crate::errln!("psg lsp: internal error while handling {method}"),
                }
            }
            Message::Response(_) => {}
        }
    }
    Ok(())
}

struct Server<'a> {
    documents: HashMap<Uri, Document>,
    connection: &'a Connection,
    /// The solves started from the code lens, in the background.
    solves: Solves,
}

fn params<P: DeserializeOwned>(value: Value) -> Result<P, Response> {
    serde_json::from_value(value)
        .map_err(|error| Response::new_err(RequestId::from(0), ErrorCode::InvalidParams as i32, error.to_string()))
}

impl Server<'_> {
    fn publish(&self, uri: &Uri) -> Result<(), Error> {
        let (diagnostics, version) = match self.documents.get(uri) {
            Some(document) => (features::diagnostics(document, uri), Some(document.version)),
            None => (Vec::new(), None),
        };
        let params = PublishDiagnosticsParams { uri: uri.clone(), diagnostics, version };
        let notification = Notification::new(PublishDiagnostics::METHOD.to_string(), params);
        self.connection.sender.send(Message::Notification(notification))?;
        Ok(())
    }

    fn notification(&mut self, notification: Notification) -> Result<(), Error> {
        match notification.method.as_str() {
            DidOpenTextDocument::METHOD => {
                let params: lsp_types::DidOpenTextDocumentParams = serde_json::from_value(notification.params)?;
                let document = params.text_document;
                self.documents.insert(document.uri.clone(), Document::new(&document.text, document.version));
                self.publish(&document.uri)
            }
            DidChangeTextDocument::METHOD => {
                let params: lsp_types::DidChangeTextDocumentParams = serde_json::from_value(notification.params)?;
                // Full synchronisation: the last change is the whole text.
                if let Some(change) = params.content_changes.into_iter().last() {
                    let uri = params.text_document.uri;
                    self.solves.cancel(&uri);
                    self.documents.insert(uri.clone(), Document::new(&change.text, params.text_document.version));
                    self.publish(&uri)?;
                }
                Ok(())
            }
            DidCloseTextDocument::METHOD => {
                let params: lsp_types::DidCloseTextDocumentParams = serde_json::from_value(notification.params)?;
                self.documents.remove(&params.text_document.uri);
                self.solves.cancel(&params.text_document.uri);
                self.publish(&params.text_document.uri)
            }
            _ => Ok(()),
        }
    }

    fn document(&self, uri: &Uri) -> Result<&Document, Response> {
        self.documents.get(uri).ok_or_else(|| {
            Response::new_err(
                RequestId::from(0),
                ErrorCode::InvalidParams as i32,
                format!("{} is not open", uri.as_str()),
            )
        })
    }

    /// The document and byte offset of a position.
    fn at(&self, position: &TextDocumentPositionParams) -> Result<(&Document, usize), Response> {
        let document = self.document(&position.text_document.uri)?;
        Ok((document, document.offset(position.position)))
    }

    fn request(&mut self, request: Request) -> Response {
        let id = request.id.clone();
        match self.answer(request) {
            Ok(value) => Response { id, result: Some(value), error: None },
            Err(mut response) => {
                response.id = id;
                response
            }
        }
    }

    fn answer(&mut self, request: Request) -> Result<Value, Response> {
        let to_value = |value: serde_json::Result<Value>| {
            value.map_err(|error| {
                Response::new_err(RequestId::from(0), ErrorCode::InternalError as i32, error.to_string())
            })
        };
        match request.method.as_str() {
            HoverRequest::METHOD => {
                let p: lsp_types::HoverParams = params(request.params)?;
                let (document, offset) = self.at(&p.text_document_position_params)?;
                to_value(serde_json::to_value(features::hover(document, offset)))
            }
            GotoDefinition::METHOD => {
                let p: lsp_types::GotoDefinitionParams = params(request.params)?;
                let uri = &p.text_document_position_params.text_document.uri;
                let (document, offset) = self.at(&p.text_document_position_params)?;
                let location = features::definition(document, uri, offset).map(GotoDefinitionResponse::Scalar);
                to_value(serde_json::to_value(location))
            }
            References::METHOD => {
                let p: lsp_types::ReferenceParams = params(request.params)?;
                let uri = &p.text_document_position.text_document.uri;
                let (document, offset) = self.at(&p.text_document_position)?;
                let include = p.context.include_declaration;
                to_value(serde_json::to_value(features::references(document, uri, offset, include)))
            }
            PrepareRenameRequest::METHOD => {
                let p: TextDocumentPositionParams = params(request.params)?;
                let (document, offset) = self.at(&p)?;
                let answer = features::prepare_rename(document, offset).map(|occurrence| {
                    PrepareRenameResponse::RangeWithPlaceholder {
                        range: document.range(occurrence.span),
                        placeholder: document.analysis.slice(occurrence.span).to_string(),
                    }
                });
                to_value(serde_json::to_value(answer))
            }
            Rename::METHOD => {
                let p: lsp_types::RenameParams = params(request.params)?;
                let uri = &p.text_document_position.text_document.uri;
                let (document, offset) = self.at(&p.text_document_position)?;
                match features::rename(document, uri, offset, &p.new_name) {
                    Ok(edit) => to_value(serde_json::to_value(edit)),
                    Err(message) => {
                        Err(Response::new_err(RequestId::from(0), ErrorCode::RequestFailed as i32, message))
                    }
                }
            }
            DocumentSymbolRequest::METHOD => {
                let p: lsp_types::DocumentSymbolParams = params(request.params)?;
                let document = self.document(&p.text_document.uri)?;
                let symbols = DocumentSymbolResponse::Nested(features::document_symbols(document));
                to_value(serde_json::to_value(symbols))
            }
            Formatting::METHOD => {
                let p: lsp_types::DocumentFormattingParams = params(request.params)?;
                let document = self.document(&p.text_document.uri)?;
                to_value(serde_json::to_value(features::format(document)))
            }
            CodeActionRequest::METHOD => {
                let p: lsp_types::CodeActionParams = params(request.params)?;
                let document = self.document(&p.text_document.uri)?;
                let actions = features::code_actions(document, &p.text_document.uri, p.range);
                to_value(serde_json::to_value(actions))
            }
            SemanticTokensFullRequest::METHOD => {
                let p: lsp_types::SemanticTokensParams = params(request.params)?;
                let document = self.document(&p.text_document.uri)?;
                let tokens = SemanticTokens { result_id: None, data: features::semantic_tokens(document) };
                to_value(serde_json::to_value(SemanticTokensResult::Tokens(tokens)))
            }
            Completion::METHOD => {
                let p: lsp_types::CompletionParams = params(request.params)?;
                let (document, offset) = self.at(&p.text_document_position)?;
                to_value(serde_json::to_value(features::completion(document, offset)))
            }
            CodeLensRequest::METHOD => {
                let p: lsp_types::CodeLensParams = params(request.params)?;
                let document = self.document(&p.text_document.uri)?;
                to_value(serde_json::to_value(self.solves.lenses(document, &p.text_document.uri)))
            }
            ExecuteCommand::METHOD => {
                let p: lsp_types::ExecuteCommandParams = params(request.params)?;
                let uri = p
                    .arguments
                    .first()
                    .and_then(|argument| argument.as_str())
                    .and_then(|text| text.parse::<Uri>().ok());
                let (true, Some(uri)) = (p.command == solve::COMMAND, uri) else {
                    return Err(Response::new_err(
                        RequestId::from(0),
                        ErrorCode::InvalidParams as i32,
                        format!("`{}` takes the document's URI", solve::COMMAND),
                    ));
                };
                let text = self.document(&uri)?.text().to_string();
                // Answered at once: the verdict comes later as a message.
                self.solves.start(&uri, text, self.connection.sender.clone());
                Ok(Value::Null)
            }
            method => Err(Response::new_err(
                RequestId::from(0),
                ErrorCode::MethodNotFound as i32,
                format!("psg lsp does not handle `{method}`"),
            )),
        }
    }
}
