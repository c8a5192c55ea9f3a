//! The completion engine, shared by the language server and the REPL's Tab key.
//!
//! It reads the tokens before the cursor to find where it is: which declaration, and
//! in it which part (an environment guard or update, an `allow` clause, a type after
//! `:`, the input after `observe`, the value after `Enum.`). From that it offers the
//! names that may stand there: declaration keywords at the start of a line, types
//! after `input x:`, inputs after `observe`, primed inputs (`x'`) only where primes are
//! allowed (environment updates and definitions), `turn` only where it is allowed, and
//! after `u ==` the values of `u`'s enum first.

use crate::ir::{Game, Role, Sort};
use crate::syntax::lexer::{lex, LexErrorKind, Token};
use crate::syntax::parser::starts_declaration;

use super::analysis::{Analysis, DeclKind};

/// What a candidate is, for the editor's icon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CandidateKind {
    Keyword,
    Input,
    Output,
    Enum,
    EnumValue,
    Const,
    Define,
    Sensor,
    Type,
    /// A REPL command.
    Command,
    /// A built-in function (`abs`, `min`, `max`).
    Function,
}

/// One completion.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Candidate {
    pub label: String,
    pub kind: CandidateKind,
    /// A short description ("real input", "value of Move").
    pub detail: String,
    /// Lower comes first: the values of the enum on the other side of `==` are 0.
    pub rank: u8,
}

/// The candidates at a cursor, and where the word they replace starts.
#[derive(Debug, Clone, Default)]
pub struct Completions {
    /// The byte offset where the word under the cursor starts.
    pub start: usize,
    /// The part of the word before the cursor.
    pub prefix: String,
    /// Best first (by rank, then in declaration order).
    pub candidates: Vec<Candidate>,
}

impl Completions {
    /// The labels that start with the prefix, best first (what a terminal offers).
    pub fn matching(&self) -> Vec<&Candidate> {
        self.candidates.iter().filter(|candidate| candidate.label.starts_with(&self.prefix)).collect()
    }
}

/// What kind of name an entry of the [`Vocabulary`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum NameKind {
    Input,
    Output,
    Const,
    Define,
    Sensor,
    Enum,
    EnumValue,
}

/// One declared name.
#[derive(Debug, Clone)]
pub struct Entry {
    pub name: String,
    pub kind: NameKind,
    /// For enum-typed variables their enum, for enum values their enum.
    pub enum_type: Option<String>,
    pub detail: String,
}

/// The names a model declares, from its syntax ([`Vocabulary::from_analysis`]) or from
/// its lowered game ([`Vocabulary::from_game`], for the REPL).
#[derive(Debug, Clone, Default)]
pub struct Vocabulary {
    pub entries: Vec<Entry>,
}

impl Vocabulary {
    pub fn from_analysis(analysis: &Analysis) -> Vocabulary {
        let mut entries = Vec::new();
        // A set, not a search of `entries`: that was quadratic in the declarations
        // (114 s for one completion in a file of 200,000 definitions).
        let mut seen: std::collections::HashSet<(String, NameKind, Option<String>)> = Default::default();
        for (index, decl) in analysis.decls.iter().enumerate() {
            let type_name = || match analysis.type_of(index) {
                Some(crate::syntax::ast::TypeExpr::Named(ty)) => Some(ty.name.clone()),
                _ => None,
            };
            let type_text = analysis.type_of(index).map(|ty| analysis.slice(ty.span()).to_string());
            let (kind, enum_type, detail) = match decl.kind {
                DeclKind::Game => continue,
                DeclKind::Enum => (NameKind::Enum, None, "enum".to_string()),
                DeclKind::EnumValue { owner } => {
                    let owner = analysis.decls[owner].name.clone();
                    (NameKind::EnumValue, Some(owner.clone()), format!("value of {owner}"))
                }
                DeclKind::Const => (NameKind::Const, None, "constant".to_string()),
                DeclKind::Input => (NameKind::Input, type_name(), format!("input: {}", type_text.unwrap_or_default())),
                DeclKind::Output => {
                    (NameKind::Output, type_name(), format!("output: {}", type_text.unwrap_or_default()))
                }
                DeclKind::Define => (NameKind::Define, None, "definition".to_string()),
                DeclKind::Sensor => (NameKind::Sensor, None, "predicate sensor".to_string()),
                DeclKind::Reading { .. } => {
                    (NameKind::Input, None, "input: real (a noisy sensor's reading)".to_string())
                }
            };
            if !seen.insert((decl.name.clone(), kind, enum_type.clone())) {
                continue;
            }
            entries.push(Entry { name: decl.name.clone(), kind, enum_type, detail });
        }
        Vocabulary { entries }
    }

    /// The names of a lowered game: its enums, their values and its variables.
    pub fn from_game(game: &Game) -> Vocabulary {
        let mut entries = Vec::new();
        for enumeration in &game.enums {
            entries.push(Entry {
                name: enumeration.name.clone(),
                kind: NameKind::Enum,
                enum_type: None,
                detail: "enum".to_string(),
            });
            for value in &enumeration.values {
                entries.push(Entry {
                    name: value.clone(),
                    kind: NameKind::EnumValue,
                    enum_type: Some(enumeration.name.clone()),
                    detail: format!("value of {}", enumeration.name),
                });
            }
        }
        for var in &game.variables {
            let (sort, enum_type) = match var.sort {
                Sort::Real => ("real".to_string(), None),
                Sort::Int => ("int".to_string(), None),
                Sort::Bool => ("bool".to_string(), None),
                Sort::Enum(id) => {
                    let name = game.enums.get(id.0).map(|e| e.name.clone()).unwrap_or_default();
                    (name.clone(), Some(name))
                }
            };
            let (kind, role) = match var.role {
                Role::Input => (NameKind::Input, "input"),
                Role::Output => (NameKind::Output, "output"),
            };
            entries.push(Entry { name: var.name.clone(), kind, enum_type, detail: format!("{role}: {sort}") });
        }
        Vocabulary { entries }
    }

    fn find(&self, name: &str) -> Option<&Entry> {
        self.entries.iter().find(|entry| entry.name == name && entry.kind != NameKind::EnumValue)
    }
}

/// Which names may stand in a formula at the cursor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Place {
    pub inputs: bool,
    pub outputs: bool,
    /// Primed inputs and definitions (`x'`).
    pub primes: bool,
    pub turn: bool,
    /// Only constants (a `const` or a range bound).
    pub constants_only: bool,
}

impl Place {
    /// Anything (a `define` body, a REPL formula).
    pub const ANYWHERE: Place = Place { inputs: true, outputs: true, primes: true, turn: true, constants_only: false };
    /// The current state (`init`, `always not`).
    pub const STATE: Place = Place { primes: false, ..Place::ANYWHERE };
    /// An environment update: primes allowed, no `turn`.
    pub const UPDATE: Place = Place { turn: false, ..Place::ANYWHERE };
    /// A guard: the current state, no `turn`.
    pub const GUARD: Place = Place { primes: false, turn: false, ..Place::ANYWHERE };
    /// A sensor formula: current inputs only.
    pub const SENSOR: Place = Place { outputs: false, ..Place::GUARD };
    /// The output formula of an `allow` clause: outputs only.
    pub const CHOICE: Place = Place { inputs: false, ..Place::GUARD };
    /// A constant expression.
    pub const CONSTANT: Place =
        Place { inputs: false, outputs: false, primes: false, turn: false, constants_only: true };
}

/// The declaration keywords offered at the start of a line.
const DECLARATIONS: &[&str] = &[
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
];

/// The word under the cursor: where it starts (just after the last character before
/// `offset` that cannot be in a name, which may be several bytes long: `café`).
fn word_start(text: &str, offset: usize) -> usize {
    text[..offset]
        .char_indices()
        .rev()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
        .map_or(0, |(index, c)| index + c.len_utf8())
}

fn keyword(label: &str, rank: u8) -> Candidate {
    Candidate { label: label.to_string(), kind: CandidateKind::Keyword, detail: "keyword".to_string(), rank }
}

/// Whether a declaration starts at token `index`: as the parser splits declarations,
/// and also at `system {` or `environment {` at the start of a line, which the parser
/// takes as a value after an unfinished `u ==` on the line before (the user is
/// typing that line).
fn starts_here(text: &str, tokens: &[(Token<'_>, crate::syntax::Span)], index: usize) -> bool {
    if starts_declaration(tokens, index) {
        return true;
    }
    let (token, span) = tokens[index];
    let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    matches!(token, Token::System | Token::Environment)
        && text[line_start..span.start].trim().is_empty()
        && tokens.get(index + 1).is_some_and(|(next, _)| *next == Token::LBrace)
}

/// Completions at byte `offset` of a whole document.
pub fn document(analysis: &Analysis, offset: usize) -> Completions {
    let text = analysis.text.as_str();
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let start = word_start(text, offset);
    let prefix = text[start..offset].to_string();
    let before = &text[..start];
    let lexed = lex(before);
    let mut completions = Completions { start, prefix, candidates: Vec::new() };
    // Nothing to offer inside a comment.
    let in_line_comment =
        lexed.comments.last().is_some_and(|comment| comment.text.starts_with("//") && comment.span.end == start);
    if in_line_comment || lexed.errors.iter().any(|error| error.kind == LexErrorKind::UnterminatedComment) {
        return completions;
    }
    let tokens: Vec<Token<'_>> = lexed.tokens.iter().map(|(token, _)| *token).collect();
    let vocabulary = Vocabulary::from_analysis(analysis);
    let line_start = before.rfind('\n').map_or(0, |index| index + 1);
    let at_line_start = before[line_start..].trim().is_empty();
    let declaration = (0..lexed.tokens.len()).rev().find(|&index| starts_here(before, &lexed.tokens, index));
    let in_declaration = declaration.map_or(&tokens[..0], |index| &tokens[index..]);
    let open_braces = in_declaration.iter().filter(|t| **t == Token::LBrace).count()
        > in_declaration.iter().filter(|t| **t == Token::RBrace).count();
    let previous = tokens.last().copied();

    // At the start of a line, after something that can end a declaration, a new
    // declaration begins; after an operator the formula goes on.
    let ends_declaration = matches!(
        previous,
        None | Some(
            Token::Ident(_)
                | Token::Number(_)
                | Token::RParen
                | Token::RBrace
                | Token::RBracket
                | Token::Prime
                | Token::True
                | Token::False
                | Token::Always
                | Token::Never
                | Token::Real
                | Token::Int
                | Token::Bool
                | Token::Turn
                | Token::System
                | Token::Environment
        )
    );
    if at_line_start && !open_braces && ends_declaration {
        for word in DECLARATIONS {
            completions.candidates.push(keyword(word, 0));
        }
        for goal in ["always not", "eventually", "always eventually", "eventually always"] {
            completions.candidates.push(keyword(goal, 0));
        }
        return completions;
    }
    let place = match in_declaration.first() {
        None => return completions,
        Some(Token::Game) | Some(Token::Enum) => return completions,
        Some(Token::Input) | Some(Token::Output) => {
            if previous == Some(Token::Colon) {
                let output = in_declaration.first() == Some(&Token::Output);
                if !output {
                    for ty in ["real", "int", "bool"] {
                        completions.candidates.push(Candidate {
                            label: ty.to_string(),
                            kind: CandidateKind::Type,
                            detail: "type".to_string(),
                            rank: 1,
                        });
                    }
                }
                push_names(&mut completions, &vocabulary, |entry| entry.kind == NameKind::Enum, 0);
                return completions;
            }
            if in_declaration.contains(&Token::LBracket) {
                Place::CONSTANT
            } else {
                return completions;
            }
        }
        Some(Token::Const) => Place::CONSTANT,
        Some(Token::Observe) => {
            // `observe a, b, ...`: still in the list of inputs while every token after
            // `observe` is a name or a comma.
            let in_list = in_declaration[1..].iter().all(|token| matches!(token, Token::Ident(_) | Token::Comma));
            match previous {
                Some(Token::Observe | Token::Comma) if in_list => {
                    push_names(&mut completions, &vocabulary, |entry| entry.kind == NameKind::Input, 0);
                    return completions;
                }
                Some(Token::Ident(_)) if in_list => {
                    for word in ["always", "never", "when", "within"] {
                        completions.candidates.push(keyword(word, 0));
                    }
                    return completions;
                }
                _ => Place::SENSOR,
            }
        }
        Some(Token::Sensor) => Place::SENSOR,
        Some(Token::Define) => Place::ANYWHERE,
        Some(Token::Init) | Some(Token::Always) | Some(Token::Eventually) | Some(Token::Hint) => Place::STATE,
        Some(Token::System) => {
            if at_line_start || previous == Some(Token::LBrace) {
                completions.candidates.push(keyword("allow", 0));
                completions.candidates.push(keyword("when", 1));
                return completions;
            }
            let allow = in_declaration.iter().rposition(|t| *t == Token::Allow);
            let when = in_declaration.iter().rposition(|t| *t == Token::When);
            let colon = in_declaration.iter().rposition(|t| *t == Token::Colon);
            // An `allow` clause has one `when`; a later `when` starts an update of the
            // system's move (`when u == inc: n' == n + 1`).
            let allows_when =
                allow.and_then(|a| in_declaration[a..].iter().position(|t| *t == Token::When).map(|w| a + w));
            match (allow, when) {
                (_, Some(w)) if Some(w) != allows_when && allow.is_none_or(|a| w > a) => match colon {
                    Some(c) if c > w => Place::UPDATE,
                    _ => Place::GUARD,
                },
                (Some(a), Some(w)) if w > a => Place::GUARD,
                (Some(_), _) => {
                    completions.candidates.push(keyword("when", 2));
                    Place::CHOICE
                }
                _ => return completions,
            }
        }
        Some(Token::Environment) => {
            if in_declaration.contains(&Token::LBrace) {
                if at_line_start || previous == Some(Token::LBrace) {
                    completions.candidates.push(keyword("when", 0));
                    return completions;
                }
                let when = in_declaration.iter().rposition(|t| *t == Token::When);
                let colon = in_declaration.iter().rposition(|t| *t == Token::Colon);
                match (when, colon) {
                    (Some(w), Some(c)) if c > w => {
                        // `free x`: a conjunct of a branch body only.
                        completions.candidates.push(keyword("free", 3));
                        Place::UPDATE
                    }
                    (Some(_), _) => Place::GUARD,
                    _ => return completions,
                }
            } else {
                Place::UPDATE
            }
        }
        Some(_) => Place::ANYWHERE,
    };
    formula_candidates(&mut completions, &vocabulary, &tokens, place);
    completions.candidates.sort_by_key(|candidate| candidate.rank);
    completions
}

/// Completions of a formula on its own (the REPL's `:sat`): `before` is its text up
/// to the cursor.
pub fn formula(vocabulary: &Vocabulary, before: &str, place: Place) -> Completions {
    let start = word_start(before, before.len());
    let lexed = lex(&before[..start]);
    let tokens: Vec<Token<'_>> = lexed.tokens.iter().map(|(token, _)| *token).collect();
    let mut completions = Completions { start, prefix: before[start..].to_string(), candidates: Vec::new() };
    formula_candidates(&mut completions, vocabulary, &tokens, place);
    completions.candidates.sort_by_key(|candidate| candidate.rank);
    completions
}

fn push_names(completions: &mut Completions, vocabulary: &Vocabulary, keep: impl Fn(&Entry) -> bool, rank: u8) {
    for entry in vocabulary.entries.iter().filter(|entry| keep(entry)) {
        completions.candidates.push(candidate(entry, entry.name.clone(), rank));
    }
}

fn candidate(entry: &Entry, label: String, rank: u8) -> Candidate {
    let kind = match entry.kind {
        NameKind::Input => CandidateKind::Input,
        NameKind::Output => CandidateKind::Output,
        NameKind::Const => CandidateKind::Const,
        NameKind::Define => CandidateKind::Define,
        NameKind::Sensor => CandidateKind::Sensor,
        NameKind::Enum => CandidateKind::Enum,
        NameKind::EnumValue => CandidateKind::EnumValue,
    };
    Candidate { label, kind, detail: entry.detail.clone(), rank }
}

/// The names that may stand in a formula at `place`, after `tokens`.
fn formula_candidates(completions: &mut Completions, vocabulary: &Vocabulary, tokens: &[Token<'_>], place: Place) {
    let n = tokens.len();
    // `Enum.` offers that enum's values only.
    if n >= 2 && tokens[n - 1] == Token::Dot {
        if let Token::Ident(name) = tokens[n - 2] {
            push_names(
                completions,
                vocabulary,
                |entry| entry.kind == NameKind::EnumValue && entry.enum_type.as_deref() == Some(name),
                0,
            );
            return;
        }
    }
    // After `==`/`!=`: the enum of the other side, if it has one.
    let compared = if n >= 2 && matches!(tokens[n - 1], Token::EqEq | Token::NotEq) {
        let mut operand = n - 2;
        if tokens[operand] == Token::Prime && operand > 0 {
            operand -= 1;
        }
        match tokens[operand] {
            Token::Turn => {
                completions.candidates.push(keyword("system", 0));
                completions.candidates.push(keyword("environment", 0));
                return;
            }
            Token::Ident(_) if operand >= 2 && tokens[operand - 1] == Token::Dot => match tokens[operand - 2] {
                Token::Ident(ty) => Some(ty.to_string()),
                _ => None,
            },
            Token::Ident(name) => vocabulary.find(name).and_then(|entry| entry.enum_type.clone()).or_else(|| {
                vocabulary
                    .entries
                    .iter()
                    .find(|entry| entry.kind == NameKind::EnumValue && entry.name == name)
                    .and_then(|entry| entry.enum_type.clone())
            }),
            _ => None,
        }
    } else {
        None
    };
    if let Some(enum_type) = &compared {
        push_names(
            completions,
            vocabulary,
            |entry| entry.kind == NameKind::EnumValue && entry.enum_type.as_ref() == Some(enum_type),
            0,
        );
    }
    for entry in &vocabulary.entries {
        let allowed = match entry.kind {
            NameKind::Const => true,
            _ if place.constants_only => false,
            NameKind::Input => place.inputs,
            NameKind::Output => place.outputs,
            NameKind::Define => true,
            NameKind::Enum | NameKind::EnumValue => place.outputs || place.inputs,
            NameKind::Sensor => false,
        };
        if !allowed {
            continue;
        }
        if entry.kind == NameKind::EnumValue && compared.is_some() && entry.enum_type == compared {
            continue;
        }
        let rank = if compared.is_some() { 2 } else { 1 };
        completions.candidates.push(candidate(entry, entry.name.clone(), rank));
        if place.primes && matches!(entry.kind, NameKind::Input | NameKind::Define) {
            let mut primed = candidate(entry, format!("{}'", entry.name), rank);
            primed.detail = format!("next value ({})", entry.detail);
            completions.candidates.push(primed);
        }
    }
    for (function, meaning) in crate::check::FUNCTIONS {
        completions.candidates.push(Candidate {
            label: function.to_string(),
            kind: CandidateKind::Function,
            detail: meaning.to_string(),
            rank: 2,
        });
    }
    if !place.constants_only {
        for word in ["true", "false", "if", "then", "else"] {
            completions.candidates.push(keyword(word, 3));
        }
        if place.turn {
            completions.candidates.push(keyword("turn", 3));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MODEL: &str = "enum Move { right, left }\nenum Lamp { off, on }\nconst c = 2\ninput x: real\ninput door: Lamp\noutput u: Move\nobserve x always\ninit x == 0\nenvironment {\n  when u == right: x' == x + 1\n}\nalways not x >= 9\n";

    fn labels_at(text: &str, marker: &str) -> Vec<String> {
        let offset = text.find(marker).map_or(text.len(), |at| at + marker.len());
        let analysis = Analysis::new(text);
        document(&analysis, offset).matching().iter().map(|candidate| candidate.label.clone()).collect()
    }

    #[test]
    fn enum_values_of_the_other_side_come_first() {
        let text = MODEL.replace("always not x >= 9", "always not u == ");
        let labels = labels_at(&text, "always not u == ");
        assert_eq!(&labels[..2], ["right", "left"]);
        assert!(!labels.contains(&"x'".to_string()), "no primes in a specification: {labels:?}");
    }

    #[test]
    fn primes_only_in_updates() {
        let text = MODEL.replace("x' == x + 1", "x' == x + 1 && ");
        let labels = labels_at(&text, "x + 1 && ");
        assert!(labels.contains(&"x'".to_string()), "{labels:?}");
        let guard = labels_at(MODEL, "when ");
        assert!(!guard.contains(&"x'".to_string()), "{guard:?}");
        assert!(guard.contains(&"u".to_string()));
    }

    #[test]
    fn system_updates_complete_like_branches() {
        let text = MODEL.replace("init x == 0\n", "init x == 0\nsystem {\n  allow u == left when x >= 1\n  \n}\n");
        let start = labels_at(&text, "x >= 1\n  ");
        assert!(start.contains(&"allow".to_string()) && start.contains(&"when".to_string()), "{start:?}");
        let body = text.replace("x >= 1\n  \n", "x >= 1\n  when u == right: ");
        let labels = labels_at(&body, "when u == right: ");
        assert!(labels.contains(&"x'".to_string()), "{labels:?}");
        let condition = text.replace("x >= 1\n  \n", "x >= 1\n  when ");
        let labels = labels_at(&condition, "x >= 1\n  when ");
        assert!(!labels.contains(&"x'".to_string()) && labels.contains(&"u".to_string()), "{labels:?}");
    }

    #[test]
    fn observe_offers_inputs_and_types_after_colon() {
        let text = MODEL.replace("observe x always", "observe ");
        assert_eq!(labels_at(&text, "observe "), ["x", "door"]);
        let text = MODEL.replace("input x: real", "input x: ");
        let labels = labels_at(&text, "input x: ");
        assert!(labels.contains(&"real".to_string()) && labels.contains(&"Move".to_string()), "{labels:?}");
        let labels = labels_at(MODEL, "\n");
        assert!(labels.contains(&"observe".to_string()), "{labels:?}");
    }

    #[test]
    fn an_observe_list_offers_inputs_after_a_comma_and_the_observation_after_a_name() {
        let text = MODEL.replace("observe x always", "observe x, ");
        assert_eq!(labels_at(&text, "observe x, "), ["x", "door"]);
        let text = MODEL.replace("observe x always", "observe x, door ");
        assert_eq!(labels_at(&text, "observe x, door "), ["always", "never", "when", "within"]);
        let text = MODEL.replace("observe x always", "observe x, door when ");
        assert!(labels_at(&text, "observe x, door when ").contains(&"x".to_string()));
    }

    #[test]
    fn a_word_after_a_character_of_several_bytes_starts_after_all_of_it() {
        let text = "game g // café 😀 note\ninput x: real\n";
        let analysis = Analysis::new(text);
        for offset in 0..=text.len() {
            let completions = document(&analysis, offset);
            assert!(text.is_char_boundary(completions.start), "offset {offset}");
        }
        assert_eq!(word_start("é1", 3), 2);
        assert_eq!(word_start("a😀bc", 7), 5);
    }

    #[test]
    fn the_vocabulary_keeps_each_name_once_in_declaration_order() {
        let text = "enum A { on, off }\nenum B { on, dim }\ninput x: real\ninput x: int\ndefine d = x >= 1\ndefine d = x >= 2\n";
        let vocabulary = Vocabulary::from_analysis(&Analysis::new(text));
        let names: Vec<(&str, Option<&str>)> =
            vocabulary.entries.iter().map(|e| (e.name.as_str(), e.enum_type.as_deref())).collect();
        assert_eq!(
            names,
            [
                ("A", None),
                ("on", Some("A")),
                ("off", Some("A")),
                ("B", None),
                ("on", Some("B")),
                ("dim", Some("B")),
                ("x", None),
                ("d", None)
            ]
        );
    }

    #[test]
    fn qualified_values_and_constants() {
        let text = MODEL.replace("always not x >= 9", "always not door == Lamp.");
        assert_eq!(labels_at(&text, "Lamp."), ["off", "on"]);
        let text = MODEL.replace("const c = 2", "const c = 2\nconst d = ");
        assert_eq!(labels_at(&text, "const d = "), ["c", "abs", "min", "max"]);
    }

    #[test]
    fn a_branch_body_offers_free() {
        let text = MODEL.replace("x' == x + 1", "x' == x + 1 && ");
        let labels = labels_at(&text, "x + 1 && ");
        assert!(labels.contains(&"free".to_string()), "{labels:?}");
        let guard = labels_at(MODEL, "when ");
        assert!(!guard.contains(&"free".to_string()), "{guard:?}");
    }

    #[test]
    fn a_reach_goal_is_offered_and_completes_as_a_state_formula() {
        let text = MODEL.replace("always not x >= 9", "eventually u == ");
        let labels = labels_at(&text, "eventually u == ");
        assert!(labels.contains(&"right".to_string()), "{labels:?}");
    }

    #[test]
    fn buchi_and_co_buchi_goals_are_offered_and_complete_as_state_formulas() {
        let text = format!("{MODEL}al");
        assert_eq!(labels_at(&text, &text), ["always not", "always eventually"]);
        let text = format!("{MODEL}ev");
        assert_eq!(labels_at(&text, &text), ["eventually", "eventually always"]);
        for goal in ["always eventually", "eventually always"] {
            let text = MODEL.replace("always not x >= 9", &format!("{goal} u == "));
            let labels = labels_at(&text, &format!("{goal} u == "));
            assert!(labels.contains(&"right".to_string()), "{goal}: {labels:?}");
        }
    }

    #[test]
    fn formulas_offer_the_built_in_functions() {
        let text = MODEL.replace("always not x >= 9", "always not ");
        let labels = labels_at(&text, "always not ");
        for function in ["abs", "min", "max"] {
            assert!(labels.contains(&function.to_string()), "{labels:?}");
        }
    }
}
