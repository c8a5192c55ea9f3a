//! The reactive-program-game format (`.rpg`, as rpgsolve and Issy read it) as a
//! syntax tree: a hand-written lexer (parentheses, `;` comments, everything else an
//! atom) and a recursive-descent parser of the declarations `type`, `input`,
//! `output`, `loc`, `init` and `trans`, with prefix (SMT-LIB-like) terms kept as
//! s-expressions for `translate` to type. Names are resolved by `translate`, so a
//! declaration may come after its use; this module only knows the shape of the file.
//!
//! Nothing here recurses on unbounded depth: s-expressions are read with an explicit
//! stack but at most [`MAX_TERM_NESTING`] deep, and `if … then … else …` nests at most
//! [`MAX_IF_NESTING`] levels (I0012), so
//! that `translate`, which recurses on both, sees bounded depth.

use crate::diagnostic::Diagnostic;
use crate::syntax::Span;

/// The deepest nesting of `if` in a transition, and of parentheses in a term: far
/// past any public benchmark (of the 137 files, the deepest nests `if` 52 levels and
/// parentheses 5), and small enough for the translation's recursion on a 2 MiB thread
/// in a debug build (a term's level costs more stack than an `if`'s).
pub const MAX_IF_NESTING: usize = 200;
pub const MAX_TERM_NESTING: usize = 64;

/// One token of an `.rpg` file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Token {
    Open,
    Close,
    /// Any run of characters other than whitespace, parentheses and `;`.
    Atom(String),
}

/// Splits the source into tokens with their spans; `;` starts a comment to the end
/// of the line (as rpgsolve's lexer has it).
pub fn lex(source: &str) -> Vec<(Token, Span)> {
    let mut tokens = Vec::new();
    let mut chars = source.char_indices().peekable();
    while let Some((start, c)) = chars.next() {
        match c {
            ';' => {
                for (_, c) in chars.by_ref() {
                    if c == '\n' {
                        break;
                    }
                }
            }
            '(' => tokens.push((Token::Open, Span::new(start, start + 1))),
            ')' => tokens.push((Token::Close, Span::new(start, start + 1))),
            c if c.is_whitespace() || c == '\u{feff}' => {}
            _ => {
                let mut end = start + c.len_utf8();
                while let Some(&(index, next)) = chars.peek() {
                    if next.is_whitespace() || matches!(next, '(' | ')' | ';') {
                        break;
                    }
                    end = index + next.len_utf8();
                    chars.next();
                }
                tokens.push((Token::Atom(source[start..end].to_string()), Span::new(start, end)));
            }
        }
    }
    tokens
}

/// A name as written, with where.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Name {
    pub text: String,
    pub span: Span,
}

/// A prefix term, as read: an atom or a parenthesised list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Sexp {
    Atom(Name),
    List(Vec<Sexp>, Span),
}

impl Sexp {
    pub fn span(&self) -> Span {
        match self {
            Sexp::Atom(name) => name.span,
            Sexp::List(_, span) => *span,
        }
    }
}

/// Whether a variable is the environment's (`input`) or a program variable the
/// system's choices set (`output`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Input,
    Output,
}

/// `input NAME SORT` or `output NAME SORT`; the sort as written (`Int`, `BInt`, ...).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Variable {
    pub role: Role,
    pub name: Name,
    pub sort: Name,
}

/// `loc NAME VALUE`: the value is the location's colour (Parity) or whether it is
/// in the objective's set (nonzero).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Location {
    pub name: Name,
    pub value: Name,
}

/// One choice of a `sys (…)`: simultaneous assignments, then the target location.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Choice {
    pub assignments: Vec<(Name, Sexp)>,
    pub target: Name,
    pub span: Span,
}

/// The body of `trans LOC`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Transition {
    If {
        condition: Sexp,
        then: Box<Transition>,
        otherwise: Box<Transition>,
    },
    Sys {
        choices: Vec<Choice>,
        span: Span,
    },
    /// A bare location: the one choice without assignments.
    Goto(Name),
}

/// `trans LOC BODY`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Trans {
    pub location: Name,
    pub body: Transition,
}

/// A whole `.rpg` file, declarations in source order per kind.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RpgFile {
    /// Every `type` line (more than one is an error for `translate`).
    pub objectives: Vec<Name>,
    pub variables: Vec<Variable>,
    pub locations: Vec<Location>,
    pub inits: Vec<Name>,
    pub transitions: Vec<Trans>,
}

struct Parser<'t> {
    tokens: &'t [(Token, Span)],
    position: usize,
    /// The end of the source, for "ends too early".
    end: Span,
}

type Parsed<T> = Result<T, Diagnostic>;

fn expected(what: &str, found: Option<&(Token, Span)>, end: Span) -> Diagnostic {
    match found {
        None => Diagnostic::error("I0002", format!("the file ends where {what} was expected"), end, "file ends here")
            .with_help("a declaration is cut off; check that every `(` is closed"),
        Some((token, span)) => {
            let shown = match token {
                Token::Open => "`(`".to_string(),
                Token::Close => "`)`".to_string(),
                Token::Atom(text) => format!("`{text}`"),
            };
            Diagnostic::error("I0001", format!("expected {what}, found {shown}"), *span, format!("expected {what}"))
        }
    }
}

impl Parser<'_> {
    fn peek(&self) -> Option<&(Token, Span)> {
        self.tokens.get(self.position)
    }

    fn atom(&mut self, what: &str) -> Parsed<Name> {
        match self.peek() {
            Some((Token::Atom(text), span)) => {
                let name = Name { text: text.clone(), span: *span };
                self.position += 1;
                Ok(name)
            }
            other => Err(expected(what, other, self.end)),
        }
    }

    fn keyword(&mut self, keyword: &str) -> Parsed<()> {
        match self.peek() {
            Some((Token::Atom(text), _)) if text == keyword => {
                self.position += 1;
                Ok(())
            }
            other => Err(expected(&format!("`{keyword}`"), other, self.end)),
        }
    }

    fn open(&mut self, what: &str) -> Parsed<Span> {
        match self.peek() {
            Some((Token::Open, span)) => {
                let span = *span;
                self.position += 1;
                Ok(span)
            }
            other => Err(expected(what, other, self.end)),
        }
    }

    /// Whether the next token is `)`, consuming it if so.
    fn close(&mut self) -> Option<Span> {
        match self.peek() {
            Some((Token::Close, span)) => {
                let span = *span;
                self.position += 1;
                Some(span)
            }
            _ => None,
        }
    }

    /// One term, read with an explicit stack of open lists.
    fn sexp(&mut self) -> Parsed<Sexp> {
        let mut stack: Vec<(Vec<Sexp>, Span)> = Vec::new();
        loop {
            let finished = match self.peek() {
                None => return Err(expected("a term", None, self.end)),
                Some((Token::Atom(text), span)) => Sexp::Atom(Name { text: text.clone(), span: *span }),
                Some((Token::Open, span)) => {
                    if stack.len() >= MAX_TERM_NESTING {
                        return Err(Diagnostic::error(
                            "I0012",
                            format!("a term nested more than {MAX_TERM_NESTING} levels deep"),
                            *span,
                            "too deep",
                        ));
                    }
                    stack.push((Vec::new(), *span));
                    self.position += 1;
                    continue;
                }
                Some((Token::Close, span)) => match stack.pop() {
                    Some((items, open)) => Sexp::List(items, open.to(*span)),
                    None => return Err(expected("a term", self.peek(), self.end)),
                },
            };
            self.position += 1;
            match stack.last_mut() {
                Some((items, _)) => items.push(finished),
                None => return Ok(finished),
            }
        }
    }

    /// `( (NAME TERM)* ) TARGET`
    fn choice(&mut self) -> Parsed<Choice> {
        let start = self.open("`(` opening a choice's assignments")?;
        let mut assignments = Vec::new();
        while self.close().is_none() {
            self.open("`(` opening an assignment `(VARIABLE TERM)`")?;
            let variable = self.atom("the variable an assignment sets")?;
            let value = self.sexp()?;
            if self.close().is_none() {
                return Err(expected("`)` closing the assignment", self.peek(), self.end));
            }
            assignments.push((variable, value));
        }
        let target = self.atom("the location a choice goes to")?;
        Ok(Choice { assignments, span: start.to(target.span), target })
    }

    fn transition(&mut self, depth: usize) -> Parsed<Transition> {
        let Some((Token::Atom(word), span)) = self.peek().cloned() else {
            return Err(expected("a transition (`if`, `sys` or a location)", self.peek(), self.end));
        };
        match word.as_str() {
            "if" => {
                if depth >= MAX_IF_NESTING {
                    return Err(Diagnostic::error(
                        "I0012",
                        format!("`if` nested more than {MAX_IF_NESTING} levels deep"),
                        span,
                        "too deep",
                    ));
                }
                self.position += 1;
                let condition = self.sexp()?;
                self.keyword("then")?;
                let then = self.transition(depth + 1)?;
                self.keyword("else")?;
                let otherwise = self.transition(depth + 1)?;
                Ok(Transition::If { condition, then: Box::new(then), otherwise: Box::new(otherwise) })
            }
            "sys" => {
                self.position += 1;
                let open = self.open("`(` opening the system's choices")?;
                let mut choices = Vec::new();
                let close = loop {
                    if let Some(close) = self.close() {
                        break close;
                    }
                    if self.peek().is_none() {
                        return Err(expected("`)` closing the system's choices", None, self.end));
                    }
                    choices.push(self.choice()?);
                };
                let span = open.to(close);
                if choices.is_empty() {
                    return Err(Diagnostic::error("I0009", "a `sys` with no choice", span, "no choice")
                        .with_help("give at least one choice `((VARIABLE TERM) ...) LOCATION`"));
                }
                Ok(Transition::Sys { choices, span })
            }
            _ => {
                self.position += 1;
                Ok(Transition::Goto(Name { text: word, span }))
            }
        }
    }

    fn file(&mut self) -> Parsed<RpgFile> {
        let mut file = RpgFile::default();
        while let Some((token, span)) = self.peek().cloned() {
            let Token::Atom(word) = token else {
                return Err(expected(
                    "a declaration (`type`, `input`, `output`, `loc`, `init`, `trans`)",
                    self.peek(),
                    self.end,
                ));
            };
            self.position += 1;
            match word.as_str() {
                "type" => file.objectives.push(self.atom("the objective (`Safety`, `Reach`, ...)")?),
                "input" | "output" => {
                    let role = if word == "input" { Role::Input } else { Role::Output };
                    let name = self.atom("the variable's name")?;
                    let sort = self.atom("the variable's sort (`Int`, `Real`, `Bool`, ...)")?;
                    file.variables.push(Variable { role, name, sort });
                }
                "loc" => {
                    let name = self.atom("the location's name")?;
                    let value = self.atom("the location's value")?;
                    file.locations.push(Location { name, value });
                }
                "init" => file.inits.push(self.atom("the initial location")?),
                "trans" => {
                    let location = self.atom("the location the transition leaves")?;
                    let body = self.transition(0)?;
                    file.transitions.push(Trans { location, body });
                }
                _ => {
                    return Err(Diagnostic::error(
                        "I0001",
                        format!("expected a declaration, found `{word}`"),
                        span,
                        "not a declaration",
                    )
                    .with_help("declarations start with `type`, `input`, `output`, `loc`, `init` or `trans`"))
                }
            }
        }
        Ok(file)
    }
}

/// Parses an `.rpg` file; the first syntax error is the result otherwise (the format
/// has no separators to recover at).
pub fn parse(source: &str) -> Result<RpgFile, Diagnostic> {
    let tokens = lex(source);
    let end = Span::new(source.len(), source.len());
    Parser { tokens: &tokens, position: 0, end }.file()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn atoms(source: &str) -> Vec<String> {
        lex(source)
            .into_iter()
            .map(|(token, _)| match token {
                Token::Open => "(".to_string(),
                Token::Close => ")".to_string(),
                Token::Atom(text) => text,
            })
            .collect()
    }

    #[test]
    fn the_lexer_splits_at_parentheses_and_skips_comments() {
        assert_eq!(
            atoms("(+ x 1) ; a comment (\n(<= a-b 0.5)"),
            ["(", "+", "x", "1", ")", "(", "<=", "a-b", "0.5", ")"]
        );
        let spans: Vec<Span> = lex("ab (c)").into_iter().map(|(_, span)| span).collect();
        assert_eq!(spans, [Span::new(0, 2), Span::new(3, 4), Span::new(4, 5), Span::new(5, 6)]);
    }

    #[test]
    fn declarations_are_read_in_order() {
        let file = parse("type Safety\ninput a Bool\noutput x Int\nloc l 1\nloc bad 0\ninit l\ntrans bad bad\n")
            .unwrap_or_else(|d| panic!("{d:?}"));
        assert_eq!(file.objectives[0].text, "Safety");
        assert_eq!(file.variables.len(), 2);
        assert_eq!(file.variables[1].role, Role::Output);
        assert_eq!(file.variables[1].sort.text, "Int");
        assert_eq!(file.locations[1].value.text, "0");
        assert_eq!(file.inits[0].text, "l");
        assert_eq!(file.transitions[0].body, Transition::Goto(Name { text: "bad".into(), span: Span::new(73, 76) }));
    }

    #[test]
    fn nested_ifs_and_choices_parse() {
        let file = parse("trans l if (< x 0) then bad else sys (((x (+ x 1)) (y y)) l () bad)")
            .unwrap_or_else(|d| panic!("{d:?}"));
        let Transition::If { condition, then, otherwise } = &file.transitions[0].body else { panic!("not an if") };
        assert!(matches!(condition, Sexp::List(items, _) if items.len() == 3));
        assert!(matches!(**then, Transition::Goto(ref name) if name.text == "bad"));
        let Transition::Sys { choices, .. } = &**otherwise else { panic!("not a sys") };
        assert_eq!(choices.len(), 2);
        assert_eq!(choices[0].assignments.len(), 2);
        assert_eq!(choices[0].assignments[0].0.text, "x");
        assert_eq!(choices[0].target.text, "l");
        assert!(choices[1].assignments.is_empty());
    }

    #[test]
    fn syntax_errors_have_codes_and_places() {
        let unclosed = parse("trans l sys (((x 1)) l").err().map(|d| d.code);
        assert_eq!(unclosed, Some("I0002"));
        let missing_then = parse("trans l if (< x 0) bad else bad").err();
        assert_eq!(missing_then.as_ref().map(|d| d.code), Some("I0001"));
        assert_eq!(missing_then.map(|d| d.span()), Some(Span::new(19, 22)));
        assert_eq!(parse("foo").err().map(|d| d.code), Some("I0001"));
        assert_eq!(parse("trans l sys ()").err().map(|d| d.code), Some("I0009"));
    }

    #[test]
    fn deep_nesting_is_refused_before_recursion() {
        let deep = format!("trans l if {}x{} then l else l", "(".repeat(100_000), ")".repeat(100_000));
        assert_eq!(parse(&deep).err().map(|d| d.code), Some("I0012"));
        let ifs = format!("trans l {} l{}", "if true then l else ".repeat(100_000), "");
        assert_eq!(parse(&ifs).err().map(|d| d.code), Some("I0012"));
    }
}
