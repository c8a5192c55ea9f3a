//! The identifiers model names get in generated code. A psg name is any
//! `[A-Za-z_][A-Za-z0-9_]*` that is not a psg keyword, so it may be a keyword of the
//! target language (`match`, `lambda`, `double`), a reserved identifier there (`_`,
//! `Self`, `__init__`, `_Bool`), a macro of a header the C file includes (`NULL`,
//! `stdin`), a name the generator itself uses (`psg_turn`, `Turn`, `turn`), or a name
//! that an identifier built from two names shares with another (C's `T_v` for enum
//! `T` and value `v`). Each language says which names are safe where; an unsafe name
//! becomes `m_NAME`, and a name already taken in its namespace gets `_2`, `_3`, …
//! Names are claimed in declaration order, so the same model gives the same code.

use std::collections::BTreeSet;

use crate::ir::Game;

/// The prefix of a mangled model name. No generator name and no name of the C
/// headers starts with it.
pub(crate) const PREFIX: &str = "m_";

/// One namespace of the target language: the names taken so far and which model
/// names may be used as they are.
pub(crate) struct Namespace<'r> {
    taken: BTreeSet<String>,
    unsafe_name: &'r dyn Fn(&str) -> bool,
}

impl<'r> Namespace<'r> {
    /// A namespace where `reserved` (the generator's own names) are taken and
    /// `unsafe_name` says which names must be mangled.
    pub fn new(reserved: &[&str], unsafe_name: &'r dyn Fn(&str) -> bool) -> Self {
        Namespace { taken: reserved.iter().map(|name| name.to_string()).collect(), unsafe_name }
    }

    /// The identifier for `candidate`: itself when safe and free, else `m_` and it,
    /// with a number when even that is taken.
    pub fn claim(&mut self, candidate: &str) -> String {
        let chosen = if !(self.unsafe_name)(candidate) && !self.taken.contains(candidate) {
            candidate.to_string()
        } else {
            let mangled = format!("{PREFIX}{candidate}");
            let mut chosen = mangled.clone();
            let mut number = 2;
            while self.taken.contains(&chosen) {
                chosen = format!("{mangled}_{number}");
                number += 1;
            }
            chosen
        };
        self.taken.insert(chosen.clone());
        chosen
    }
}

/// The identifiers of one generated file, indexed as the game indexes its parts.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Identifiers {
    /// Per variable (`VarId`): its field in the observation (and output) type.
    pub vars: Vec<String>,
    /// Per predicate sensor: its field.
    pub sensors: Vec<String>,
    /// Per enum: its type (Rust, C) or the name of its tuple of values (Python).
    pub enums: Vec<String>,
    /// Per enum and value: the value's identifier (Rust's variant, C's constant).
    pub values: Vec<Vec<String>>,
}

impl Identifiers {
    /// Fields in one namespace (inputs, sensors and outputs share the observation
    /// type), enum types and values by the functions the language gives.
    pub fn new(
        game: &Game,
        fields: &mut Namespace,
        mut enum_name: impl FnMut(&str) -> String,
        mut value_name: impl FnMut(usize, &str, &str) -> String,
    ) -> Self {
        let vars = game.variables.iter().map(|var| fields.claim(&var.name)).collect();
        let sensors = game.predicate_sensors.iter().map(|sensor| fields.claim(&sensor.name)).collect();
        let enums: Vec<String> = game.enums.iter().map(|ty| enum_name(&ty.name)).collect();
        let values = game
            .enums
            .iter()
            .enumerate()
            .map(|(id, ty)| ty.values.iter().map(|value| value_name(id, &ty.name, value)).collect())
            .collect();
        Identifiers { vars, sensors, enums, values }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unsafe_and_taken_names_are_mangled_and_numbered() {
        let keyword = |name: &str| name == "match";
        let mut names = Namespace::new(&["turn", "m_turn"], &keyword);
        assert_eq!(names.claim("x"), "x");
        assert_eq!(names.claim("match"), "m_match");
        assert_eq!(names.claim("m_match"), "m_m_match");
        // The generator's `turn` and `m_turn` are taken: the model's `turn` is numbered.
        assert_eq!(names.claim("turn"), "m_turn_2");
        // Two claims of one name (C's `T_v` built twice) get different identifiers.
        assert_eq!(names.claim("x"), "m_x");
        assert_eq!(names.claim("x"), "m_x_2");
    }
}
