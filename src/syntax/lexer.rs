//! The lexer: source text to tokens with byte spans, built on logos.
//!
//! Comments are tokens here (so that `psg fmt` can keep them) and are split off by
//! [`lex`] before parsing. Characters that start no token become [`LexError`]s with a
//! hint where a common mistake is recognisable (`&` for `&&`, `≤` for `<=`).

use logos::Logos;

use super::Span;

/// Every reserved word of the language. Editor grammars are checked against this list.
pub const KEYWORDS: &[&str] = &[
    "game",
    "enum",
    "const",
    "input",
    "output",
    "observe",
    "sensor",
    "hint",
    "define",
    "init",
    "system",
    "environment",
    "allow",
    "when",
    "always",
    "eventually",
    "never",
    "within",
    "not",
    "turn",
    "true",
    "false",
    "real",
    "int",
    "bool",
    "if",
    "then",
    "else",
    "free",
];

/// The error logos reports for a character that starts no token.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct InvalidCharacter;

/// One token. Identifiers and numbers borrow their text from the source.
#[derive(Logos, Debug, Clone, Copy, PartialEq, Eq)]
#[logos(skip r"[ \t\r\n\f]+")]
#[logos(error = InvalidCharacter)]
pub enum Token<'src> {
    #[token("game")]
    Game,
    #[token("enum")]
    Enum,
    #[token("const")]
    Const,
    #[token("input")]
    Input,
    #[token("output")]
    Output,
    #[token("observe")]
    Observe,
    #[token("sensor")]
    Sensor,
    #[token("hint")]
    Hint,
    #[token("define")]
    Define,
    #[token("init")]
    Init,
    #[token("system")]
    System,
    #[token("environment")]
    Environment,
    #[token("allow")]
    Allow,
    #[token("when")]
    When,
    #[token("always")]
    Always,
    #[token("eventually")]
    Eventually,
    #[token("never")]
    Never,
    #[token("within")]
    Within,
    #[token("not")]
    Not,
    #[token("turn")]
    Turn,
    #[token("true")]
    True,
    #[token("false")]
    False,
    #[token("real")]
    Real,
    #[token("int")]
    Int,
    #[token("bool")]
    Bool,
    #[token("if")]
    If,
    #[token("then")]
    Then,
    #[token("else")]
    Else,
    #[token("free")]
    Free,

    #[regex(r"[A-Za-z_][A-Za-z0-9_]*", |lex| lex.slice())]
    Ident(&'src str),
    #[regex(r"[0-9]+(\.[0-9]+)?", |lex| lex.slice())]
    Number(&'src str),

    #[token("&&")]
    AndAnd,
    #[token("||")]
    OrOr,
    #[token("!")]
    Bang,
    #[token("=>")]
    Implies,
    #[token("<=>")]
    Iff,
    #[token("==")]
    EqEq,
    #[token("!=")]
    NotEq,
    #[token("<")]
    Lt,
    #[token("<=")]
    Le,
    #[token(">")]
    Gt,
    #[token(">=")]
    Ge,
    #[token("+")]
    Plus,
    #[token("-")]
    Minus,
    #[token("*")]
    Star,
    #[token("/")]
    Slash,
    #[token("%")]
    Percent,
    #[token("'")]
    Prime,
    #[token("(")]
    LParen,
    #[token(")")]
    RParen,
    #[token("{")]
    LBrace,
    #[token("}")]
    RBrace,
    #[token("[")]
    LBracket,
    #[token("]")]
    RBracket,
    #[token("..")]
    DotDot,
    #[token(".")]
    Dot,
    #[token(":")]
    Colon,
    #[token(",")]
    Comma,
    #[token("=")]
    Assign,

    #[regex(r"//[^\n]*", |lex| lex.slice(), allow_greedy = true)]
    LineComment(&'src str),
    #[regex(r"/\*([^*]|\*+[^*/])*\*+/", |lex| lex.slice())]
    BlockComment(&'src str),
    /// `/*` with no closing `*/`: reported, and the rest of the file is skipped.
    #[regex(r"/\*([^*]|\*+[^*/])*\**", |lex| lex.slice(), priority = 0, allow_greedy = true)]
    UnterminatedComment(&'src str),
}

impl Token<'_> {
    /// How the token is named in messages ("`&&`", "a number", "`when`").
    pub fn describe(&self) -> String {
        match self {
            Token::Ident(name) => format!("name `{name}`"),
            Token::Number(text) => format!("number `{text}`"),
            Token::LineComment(_) | Token::BlockComment(_) => "comment".to_string(),
            Token::UnterminatedComment(_) => "unterminated comment".to_string(),
            other => format!("`{}`", other.text()),
        }
    }

    /// The source text of a fixed token (for identifiers and numbers: their text).
    pub fn text(&self) -> &str {
        match self {
            Token::Game => "game",
            Token::Enum => "enum",
            Token::Const => "const",
            Token::Input => "input",
            Token::Output => "output",
            Token::Observe => "observe",
            Token::Sensor => "sensor",
            Token::Hint => "hint",
            Token::Define => "define",
            Token::Init => "init",
            Token::System => "system",
            Token::Environment => "environment",
            Token::Allow => "allow",
            Token::When => "when",
            Token::Always => "always",
            Token::Eventually => "eventually",
            Token::Never => "never",
            Token::Within => "within",
            Token::Not => "not",
            Token::Turn => "turn",
            Token::True => "true",
            Token::False => "false",
            Token::Real => "real",
            Token::Int => "int",
            Token::Bool => "bool",
            Token::If => "if",
            Token::Then => "then",
            Token::Else => "else",
            Token::Free => "free",
            Token::Ident(text)
            | Token::Number(text)
            | Token::LineComment(text)
            | Token::BlockComment(text)
            | Token::UnterminatedComment(text) => text,
            Token::AndAnd => "&&",
            Token::OrOr => "||",
            Token::Bang => "!",
            Token::Implies => "=>",
            Token::Iff => "<=>",
            Token::EqEq => "==",
            Token::NotEq => "!=",
            Token::Lt => "<",
            Token::Le => "<=",
            Token::Gt => ">",
            Token::Ge => ">=",
            Token::Plus => "+",
            Token::Minus => "-",
            Token::Star => "*",
            Token::Slash => "/",
            Token::Percent => "%",
            Token::Prime => "'",
            Token::LParen => "(",
            Token::RParen => ")",
            Token::LBrace => "{",
            Token::RBrace => "}",
            Token::LBracket => "[",
            Token::RBracket => "]",
            Token::DotDot => "..",
            Token::Dot => ".",
            Token::Colon => ":",
            Token::Comma => ",",
            Token::Assign => "=",
        }
    }
}

/// A comment, kept for the formatter.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Comment {
    pub text: String,
    pub span: Span,
}

/// A character (or unterminated comment) that starts no token.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LexError {
    pub span: Span,
    pub kind: LexErrorKind,
}

/// What kind of lexical error occurred.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LexErrorKind {
    /// A character that is not part of any token, with a suggested replacement if it
    /// looks like a common mistake.
    InvalidCharacter { found: String, suggestion: Option<&'static str> },
    /// A `/*` comment that never ends.
    UnterminatedComment,
}

/// The tokens, comments and lexical errors of one source text.
#[derive(Debug, Default)]
pub struct Lexed<'src> {
    pub tokens: Vec<(Token<'src>, Span)>,
    pub comments: Vec<Comment>,
    pub errors: Vec<LexError>,
}

/// Splits `source` into tokens, comments and errors. Never fails.
pub fn lex(source: &str) -> Lexed<'_> {
    let mut out = Lexed::default();
    let mut lexer = Token::lexer(source);
    // A UTF-8 byte-order mark (editors on Windows write one) is not part of the text;
    // it is stepped over, not removed, so that spans stay offsets into `source`.
    if source.starts_with('\u{feff}') {
        lexer.bump('\u{feff}'.len_utf8());
    }
    while let Some(result) = lexer.next() {
        let range = lexer.span();
        let span = Span::new(range.start, range.end);
        match result {
            Ok(Token::LineComment(text)) | Ok(Token::BlockComment(text)) => {
                out.comments.push(Comment { text: text.trim_end().to_string(), span });
            }
            Ok(Token::UnterminatedComment(_)) => out.errors.push(LexError {
                span: Span::new(range.start, range.start + 2),
                kind: LexErrorKind::UnterminatedComment,
            }),
            Ok(token) => out.tokens.push((token, span)),
            Err(InvalidCharacter) => {
                let found = source[range.clone()].to_string();
                let suggestion = suggest_for(&found);
                out.errors.push(LexError { span, kind: LexErrorKind::InvalidCharacter { found, suggestion } });
            }
        }
    }
    out
}

fn suggest_for(found: &str) -> Option<&'static str> {
    match found {
        "&" => Some("&&"),
        "|" => Some("||"),
        "≤" => Some("<="),
        "≥" => Some(">="),
        "≠" => Some("!="),
        "¬" => Some("!"),
        "∧" => Some("&&"),
        "∨" => Some("||"),
        "→" | "⇒" => Some("=>"),
        "↔" | "⇔" => Some("<=>"),
        "’" | "′" => Some("'"),
        "~" => Some("!"),
        "#" => Some("//"),
        ";" => Some("nothing: remove the `;`, declarations need no separator"),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(source: &str) -> Vec<Token<'_>> {
        lex(source).tokens.into_iter().map(|(token, _)| token).collect()
    }

    #[test]
    fn primes_and_ranges_lex_separately() {
        assert_eq!(
            kinds("x' >= 0..5"),
            vec![Token::Ident("x"), Token::Prime, Token::Ge, Token::Number("0"), Token::DotDot, Token::Number("5")]
        );
    }

    #[test]
    fn decimals_are_one_number() {
        assert_eq!(kinds("1.5 3/2"), vec![Token::Number("1.5"), Token::Number("3"), Token::Slash, Token::Number("2")]);
    }

    #[test]
    fn comments_are_kept_apart() {
        let lexed = lex("x // one\n/* two */ y");
        assert_eq!(lexed.tokens.len(), 2);
        assert_eq!(lexed.comments.iter().map(|c| c.text.as_str()).collect::<Vec<_>>(), ["// one", "/* two */"]);
    }

    #[test]
    fn keywords_are_reserved_and_listed() {
        for keyword in KEYWORDS {
            let tokens = kinds(keyword);
            assert_eq!(tokens.len(), 1, "{keyword}");
            assert!(!matches!(tokens[0], Token::Ident(_)), "{keyword} lexes as a name");
            assert_eq!(tokens[0].text(), *keyword);
        }
        assert_eq!(kinds("games"), vec![Token::Ident("games")]);
    }

    #[test]
    fn bad_characters_get_suggestions() {
        let lexed = lex("x ≥ 2 & y");
        assert_eq!(lexed.errors.len(), 2);
        assert!(matches!(&lexed.errors[0].kind, LexErrorKind::InvalidCharacter { suggestion: Some(">="), .. }));
    }

    #[test]
    fn unterminated_comment_is_an_error() {
        let lexed = lex("x /* never closed\n y");
        assert_eq!(lexed.errors.len(), 1);
        assert_eq!(lexed.errors[0].kind, LexErrorKind::UnterminatedComment);
    }
}
