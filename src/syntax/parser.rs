//! The parser driver: splits the token stream into declarations and parses each with
//! the lalrpop grammar (`grammar/psg.lalrpop`), turning lalrpop's errors into
//! diagnostics with words instead of token names.
//!
//! Recovery works at declaration boundaries: every declaration starts with a keyword,
//! so a syntax error costs only the declaration it is in, and one run reports the errors
//! of every bad declaration.

use lalrpop_util::ParseError;

use super::ast::{Model, MAX_NESTING};
use super::lexer::{lex, Comment, LexErrorKind, Token};
use super::Span;
use crate::diagnostic::Diagnostic;

#[allow(clippy::all, clippy::pedantic, clippy::unwrap_used, unused_parens, dead_code)]
mod generated {
    include!(concat!(env!("OUT_DIR"), "/psg.rs"));
}

pub use generated::ExprParser;

/// What parsing a file produces: always a model (possibly missing the bad
/// declarations), the comments for the formatter, and the syntax diagnostics.
#[derive(Debug, Default)]
pub struct ParsedFile {
    pub model: Model,
    pub comments: Vec<Comment>,
    pub diagnostics: Vec<Diagnostic>,
    /// The declarations that did not parse, so that the checker does not also report
    /// them as missing or their names as undeclared.
    pub failed: Vec<FailedDeclaration>,
}

/// A declaration dropped because of a syntax error: its keyword and, when it got that
/// far, the name it declares.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FailedDeclaration {
    /// The keyword, or `*` when an unterminated comment hid the rest of the file.
    pub keyword: String,
    pub name: Option<String>,
    /// Every other name in the declaration (the values of a broken `enum`).
    pub names: Vec<String>,
}

/// Parses a whole `.psg` file. Never panics, never fails: errors are diagnostics.
pub fn parse(source: &str) -> ParsedFile {
    let lexed = lex(source);
    let mut diagnostics: Vec<Diagnostic> = lexed.errors.iter().map(lex_diagnostic).collect();
    let swallowed = lexed.errors.iter().any(|error| error.kind == LexErrorKind::UnterminatedComment);
    let tokens = &lexed.tokens;
    let mut items = Vec::new();
    let mut failed = Vec::new();

    let starts: Vec<usize> = (0..tokens.len()).filter(|&index| starts_declaration(tokens, index)).collect();
    if let Some(&(_, first_span)) = tokens.first() {
        if starts.first() != Some(&0) {
            let end = starts.first().map_or(tokens.len(), |&start| start);
            let last = tokens[end - 1].1;
            diagnostics.push(
                Diagnostic::error(
                    "E0005",
                    "expected a declaration",
                    Span::new(first_span.start, last.end),
                    "this is not part of any declaration",
                )
                .with_help(declaration_help()),
            );
        }
    }
    for (position, &start) in starts.iter().enumerate() {
        let end = starts.get(position + 1).copied().unwrap_or(tokens.len());
        let chunk = &tokens[start..end];
        let chunk_span = Span::new(chunk[0].1.start, chunk[chunk.len() - 1].1.end);
        // A declaration with a bad character was already reported; parsing the rest
        // of it would only produce a second, confusing error.
        let failure = || FailedDeclaration {
            keyword: chunk[0].0.text().to_string(),
            name: match chunk.get(1) {
                Some((Token::Ident(name), _)) => Some(name.to_string()),
                _ => None,
            },
            names: chunk
                .iter()
                .skip(2)
                .filter_map(|(token, _)| match token {
                    Token::Ident(name) => Some(name.to_string()),
                    _ => None,
                })
                .collect(),
        };
        if lexed.errors.iter().any(|error| chunk_span.contains(error.span.start)) {
            failed.push(failure());
            continue;
        }
        let stream = chunk.iter().map(|&(token, span)| Ok::<_, ()>((span.start, token, span.end)));
        match generated::ItemParser::new().parse(stream) {
            Ok(item) => match item.expressions().into_iter().find_map(|expr| expr.too_deep(MAX_NESTING)) {
                Some(span) => {
                    diagnostics.push(too_deep(span));
                    failed.push(failure());
                }
                None => items.push(item),
            },
            Err(error) => {
                diagnostics.push(syntax_diagnostic(error, chunk, chunk_span));
                failed.push(failure());
            }
        }
    }
    if swallowed {
        // An unterminated comment hides the rest of the file: anything may be there.
        failed.push(FailedDeclaration { keyword: "*".to_string(), name: None, names: Vec::new() });
    }
    diagnostics.sort_by_key(|diagnostic| diagnostic.span().start);
    ParsedFile { model: Model { items }, comments: lexed.comments, diagnostics, failed }
}

/// Parses one formula or term on its own (used for the REPL and for tests).
pub fn parse_expr(source: &str) -> Result<super::ast::Expr, Vec<Diagnostic>> {
    let lexed = lex(source);
    if !lexed.errors.is_empty() {
        return Err(lexed.errors.iter().map(lex_diagnostic).collect());
    }
    let stream = lexed.tokens.iter().map(|&(token, span)| Ok::<_, ()>((span.start, token, span.end)));
    let whole = Span::new(0, source.len());
    let expr = ExprParser::new().parse(stream).map_err(|error| vec![syntax_diagnostic(error, &lexed.tokens, whole)])?;
    match expr.too_deep(MAX_NESTING) {
        Some(span) => Err(vec![too_deep(span)]),
        None => Ok(expr),
    }
}

/// E0006: an expression nested deeper than [`MAX_NESTING`]. The later stages are
/// recursive over nesting (chains of one operator are walked iteratively and do not
/// count), so the limit keeps them inside the stack.
fn too_deep(span: Span) -> Diagnostic {
    Diagnostic::error(
        "E0006",
        format!("this expression is nested more than {MAX_NESTING} levels deep"),
        span,
        format!("nested deeper than {MAX_NESTING} levels (parentheses, `!`, `-`, `if`, `=>`, `<=>` each add one)"),
    )
    .with_note("a chain of one operator (`a && b && c`, `a + b - c`) counts as one level however long it is")
    .with_help(
        "name an inner part with `define` and use the name, or remove redundant parentheses and double negations",
    )
}

/// Whether the token at `index` begins a declaration. `always`, `system` and
/// `environment` also occur inside declarations (`observe x always`,
/// `turn == system`), so their position decides. Public for the language server's
/// completion, which needs the declaration the cursor is in.
pub fn starts_declaration(tokens: &[(Token<'_>, Span)], index: usize) -> bool {
    let previous = index.checked_sub(1).map(|i| tokens[i].0);
    match tokens[index].0 {
        Token::Game
        | Token::Enum
        | Token::Const
        | Token::Input
        | Token::Output
        | Token::Observe
        | Token::Sensor
        | Token::Hint
        | Token::Define
        | Token::Init => true,
        // `eventually always φ` is one declaration, as are `always eventually φ` and
        // the unsupported `always not eventually φ`.
        Token::Always => !after_observed_names(tokens, index) && previous != Some(Token::Eventually),
        Token::Eventually => !matches!(previous, Some(Token::Always | Token::Not)),
        Token::System | Token::Environment => !matches!(previous, Some(Token::EqEq | Token::NotEq)),
        _ => false,
    }
}

/// Whether the token at `index` follows `observe NAME, NAME, ...` (the `always` of
/// an `observe` line). The walk back covers one list of names, and the lists that end
/// at different `always` tokens do not overlap, so the whole split stays linear.
fn after_observed_names(tokens: &[(Token<'_>, Span)], index: usize) -> bool {
    let mut name = match index.checked_sub(1) {
        Some(previous) if matches!(tokens[previous].0, Token::Ident(_)) => previous,
        _ => return false,
    };
    while name >= 2 && tokens[name - 1].0 == Token::Comma && matches!(tokens[name - 2].0, Token::Ident(_)) {
        name -= 2;
    }
    name >= 1 && tokens[name - 1].0 == Token::Observe
}

fn declaration_help() -> &'static str {
    "a declaration starts with one of `game`, `enum`, `const`, `input`, `output`, `observe`, \
     `sensor`, `hint`, `define`, `init`, `system`, `environment`, `always not` or `eventually`"
}

fn lex_diagnostic(error: &super::lexer::LexError) -> Diagnostic {
    match &error.kind {
        LexErrorKind::InvalidCharacter { found, suggestion } => {
            let diagnostic = Diagnostic::error(
                "E0001",
                format!("unexpected character `{found}`"),
                error.span,
                "no token starts with this character",
            );
            match suggestion {
                Some(replacement) if replacement.starts_with("nothing: ") => {
                    diagnostic.with_help(replacement.trim_start_matches("nothing: ").to_string())
                }
                Some(replacement) => diagnostic.with_help(format!("write {} instead", quote_suggestion(replacement))),
                None => diagnostic.with_note(
                    "tokens are names, numbers, and the operators && || ! => <=> == != < <= > >= + - * / % ' ( ) { } [ ] .. . : , =",
                ),
            }
        }
        LexErrorKind::UnterminatedComment => {
            Diagnostic::error("E0004", "this block comment is never closed", error.span, "opened here")
                .with_help("close it with `*/`")
        }
    }
}

fn quote_suggestion(replacement: &str) -> String {
    if replacement.contains(' ') {
        replacement.to_string()
    } else {
        format!("`{replacement}`")
    }
}

fn syntax_diagnostic(
    error: ParseError<usize, Token<'_>, ()>,
    chunk: &[(Token<'_>, Span)],
    chunk_span: Span,
) -> Diagnostic {
    let keyword = chunk.first().map(|(token, _)| token.text().to_string()).unwrap_or_default();
    match error {
        ParseError::UnrecognizedToken { token: (start, token, end), expected } => {
            let span = Span::new(start, end);
            let expects = |name: &str| expected.iter().any(|e| e.trim_matches('"') == name);
            let wanted = if token == Token::Assign && expects("==") {
                "`==` or another operator".to_string()
            } else {
                describe_expected(&expected)
            };
            let mut diagnostic = Diagnostic::error(
                "E0002",
                format!("unexpected {} in this `{keyword}` declaration", token.describe()),
                span,
                format!("expected {wanted}"),
            );
            if token == Token::Assign && expects("==") {
                diagnostic =
                    diagnostic.with_help("equality is written `==`; a single `=` only appears in `const` and `define`");
            } else if token == Token::Not {
                diagnostic = diagnostic.with_help("negation is written `!`; `not` only appears in `always not`");
            } else if super::lexer::KEYWORDS.contains(&token.text()) && expects("name") {
                diagnostic =
                    diagnostic.with_help(format!("`{}` is a reserved word and cannot be used as a name", token.text()));
            } else if token == Token::Prime {
                diagnostic = diagnostic.with_help("only a variable or a `define` name can be primed, as in `x'`");
            } else if keyword == "enum" && matches!(token, Token::Ident(_)) && expects(",") {
                diagnostic = diagnostic.with_help("separate the values with commas: `enum Move { right, left }`");
            } else if matches!(keyword.as_str(), "input" | "output") && expects(":") {
                diagnostic = diagnostic
                    .with_help(format!("a {keyword} is declared with its type after a colon: `{keyword} x: real`"));
            } else if keyword == "always" && expects("not") {
                diagnostic = diagnostic.with_help("a specification is written `always not FORMULA`");
            }
            diagnostic
        }
        ParseError::UnrecognizedEof { expected, .. } => {
            let end = chunk_span.end;
            let mut diagnostic = Diagnostic::error(
                "E0003",
                format!("this `{keyword}` declaration ends too early"),
                Span::new(end, end),
                format!("expected {} here", describe_expected(&expected)),
            )
            .with_label(Span::new(chunk_span.start, chunk_span.start + keyword.len()), "the declaration starts here");
            let depth = |open: Token<'_>, close: Token<'_>| {
                chunk.iter().filter(|(t, _)| *t == open).count() as isize
                    - chunk.iter().filter(|(t, _)| *t == close).count() as isize
            };
            if depth(Token::LParen, Token::RParen) > 0 {
                diagnostic = diagnostic.with_help("a `(` is not closed");
            } else if depth(Token::LBrace, Token::RBrace) > 0 {
                diagnostic = diagnostic.with_help("a `{` is not closed");
            }
            diagnostic
        }
        ParseError::ExtraToken { token: (start, token, end) } => Diagnostic::error(
            "E0002",
            format!("unexpected {}", token.describe()),
            Span::new(start, end),
            "expected the end of the declaration",
        ),
        ParseError::InvalidToken { location } => {
            Diagnostic::error("E0001", "invalid token", Span::new(location, location), "here")
        }
        ParseError::User { .. } => Diagnostic::error("E0002", "syntax error", chunk_span, "in this declaration"),
    }
}

/// Turns lalrpop's terminal names into words: "an expression, `)` or `&&`".
fn describe_expected(expected: &[String]) -> String {
    let names: Vec<&str> = expected.iter().map(|e| e.trim_matches('"')).collect();
    let has = |name: &str| names.contains(&name);
    let mut parts: Vec<String> = Vec::new();
    // `free x` starts an expression too (the checker says where it may stand).
    let expression_start = ["name", "number", "(", "!", "-", "true", "false", "turn", "if", "free"];
    let operators = ["&&", "||", "=>", "<=>", "==", "!=", "<", "<=", ">", ">=", "+", "-", "*", "/", "%", "'", "."];
    let is_expression = has("name") && has("number") && has("(");
    if is_expression {
        parts.push("an expression".to_string());
    }
    let operator_count = names.iter().filter(|n| operators.contains(n)).count();
    if operator_count >= 4 {
        parts.push("an operator".to_string());
    }
    for name in &names {
        if (is_expression && expression_start.contains(name))
            || (operator_count >= 4 && operators.contains(name))
            || (is_expression && matches!(*name, "system" | "environment"))
        {
            continue;
        }
        parts.push(match *name {
            "name" => "a name".to_string(),
            "number" => "a number".to_string(),
            other => format!("`{other}`"),
        });
    }
    match parts.len() {
        0 => "something else".to_string(),
        1 => parts.remove(0),
        _ => {
            let last = parts.pop().unwrap_or_default();
            format!("{} or {last}", parts.join(", "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::syntax::ast::{EnvironmentBody, ItemKind};

    #[test]
    fn parses_the_running_example() {
        let source = "game room\nenum Move { right, left }\ninput x: real\noutput u: Move\n\
                      observe x always\ninit x == 4 && u == right\n\
                      environment {\n when u == right: x' == x + 2\n when u == left: x' == x - 2\n}\n\
                      always not (x >= 9 || x <= -1)\n";
        let parsed = parse(source);
        assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
        assert_eq!(parsed.model.items.len(), 8);
        let ItemKind::Environment { body: EnvironmentBody::Branches(branches) } = &parsed.model.items[6].kind else {
            panic!("expected an environment block");
        };
        assert_eq!(branches.len(), 2);
    }

    #[test]
    fn every_bad_declaration_is_reported() {
        let parsed = parse("input x real\ninput y: real\ninit x = 1\nalways not y >= 2\n");
        let codes: Vec<_> = parsed.diagnostics.iter().map(|d| d.code).collect();
        assert_eq!(codes, ["E0002", "E0002"]);
        assert_eq!(parsed.model.items.len(), 2);
        assert!(parsed.diagnostics[1].help.as_deref().unwrap_or("").contains("=="));
    }

    #[test]
    fn turn_values_do_not_start_declarations() {
        let parsed = parse("always not turn == environment && x >= 1\nobserve x always\nalways not x <= 0");
        assert!(parsed.diagnostics.is_empty(), "{:?}", parsed.diagnostics);
        assert_eq!(parsed.model.items.len(), 3);
    }

    #[test]
    fn early_end_names_what_is_missing() {
        let parsed = parse("init (x >= 1");
        assert_eq!(parsed.diagnostics[0].code, "E0003");
        assert_eq!(parsed.diagnostics[0].help.as_deref(), Some("a `(` is not closed"));
    }

    #[test]
    fn stray_tokens_before_the_first_declaration() {
        let parsed = parse("x >= 1\ninput x: real");
        assert_eq!(parsed.diagnostics[0].code, "E0005");
        assert_eq!(parsed.model.items.len(), 1);
    }
}
