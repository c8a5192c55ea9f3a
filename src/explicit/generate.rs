//! A seeded generator of small FINITE games as psg source text, for the metamorphic
//! tests of the explicit solver (and later for differential tests of the engine).
//! It writes source rather than IR so that the front end is exercised too and a
//! failing seed can be pasted into a file. The PRNG is splitmix64, hand-written so
//! the generator needs no crate and its output never changes between versions.

/// splitmix64: tiny, fast and good enough to pick shapes of toy games.
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (n > 0; the slight modulo bias does not matter here).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    pub fn chance(&mut self, percent: usize) -> bool {
        self.below(100) < percent
    }
}

/// How to vary the generated game, for metamorphic tests: the same seed gives the
/// same game up to these changes.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Variant {
    /// Replace every `observe` line by `observe x always`.
    pub all_observed: bool,
    /// Add one more predicate sensor.
    pub extra_sensor: bool,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Bool,
    Enum(usize),
    Int,
}

struct Input {
    name: String,
    kind: Kind,
}

/// The generated game for `seed`, as psg source.
pub fn random_game(seed: u64) -> String {
    random_game_variant(seed, Variant::default())
}

/// The game for `seed`, changed as `variant` says.
pub fn random_game_variant(seed: u64, variant: Variant) -> String {
    let mut rng = SplitMix64::new(seed);
    let outputs = 2 + rng.below(2);
    let inputs: Vec<Input> = (0..1 + rng.below(3))
        .map(|i| Input {
            name: format!("i{i}"),
            kind: match rng.below(3) {
                0 => Kind::Bool,
                1 => Kind::Enum(2 + rng.below(2)),
                _ => Kind::Int,
            },
        })
        .collect();

    let mut out = format!("game random_{seed}\n\n");
    out += &format!("enum Out {{ {} }}\n", (0..outputs).map(|k| format!("o{k}")).collect::<Vec<_>>().join(", "));
    for (i, input) in inputs.iter().enumerate() {
        if let Kind::Enum(n) = input.kind {
            // Value names are unique across enums, so bare values are never ambiguous.
            let values: Vec<String> = (0..n).map(|k| format!("e{i}_{k}")).collect();
            out += &format!("enum E{i} {{ {} }}\n", values.join(", "));
        }
    }
    out += "\n";
    for (i, input) in inputs.iter().enumerate() {
        let ty = match input.kind {
            Kind::Bool => "bool".to_string(),
            Kind::Enum(_) => format!("E{i}"),
            Kind::Int => "int[0..3]".to_string(),
        };
        out += &format!("input {}: {ty}\n", input.name);
    }
    out += "output u: Out\n\n";

    let mut always = Vec::new();
    for input in &inputs {
        let sensor = match rng.below(3) {
            0 => "always".to_string(),
            1 => "never".to_string(),
            _ => format!("when {}", atom(&mut rng, &inputs)),
        };
        // Which inputs are always observed in the base game decides the system guard
        // below, so that every variant draws the same game.
        if sensor == "always" {
            always.push(input);
        }
        let sensor = if variant.all_observed { "always".to_string() } else { sensor };
        out += &format!("observe {} {sensor}\n", input.name);
    }
    if rng.chance(30) {
        out += &predicate_sensor(&mut rng, &inputs, "s0");
    }
    // Drawn even when not used, so the rest of the game does not depend on `variant`.
    let extra = predicate_sensor(&mut rng, &inputs, "extra");
    if variant.extra_sensor {
        out += &extra;
    }
    out += "\n";

    let mut init: Vec<String> = Vec::new();
    for input in &inputs {
        if rng.chance(50) {
            init.push(value_atom(&mut rng, input));
        }
    }
    init.push(format!("u == o{}", rng.below(outputs)));
    out += &format!("init {}\n\n", init.join(" && "));

    if rng.chance(30) {
        let letter = rng.below(outputs);
        // Guards may read outputs and always-observed inputs only (E0108). Which
        // inputs are always observed depends on `variant`, so the choice of guard is
        // drawn the same way in every variant and falls back to an output guard.
        let pick = rng.below(inputs.len());
        let want_input = rng.chance(50);
        let input_guard = atom_for(&mut rng, &inputs[pick], &inputs);
        let output_guard = format!("u != o{}", rng.below(outputs));
        let guard =
            if want_input && always.iter().any(|i| i.name == inputs[pick].name) { input_guard } else { output_guard };
        out += &format!("system {{\n  allow u == o{letter} when {guard}\n}}\n\n");
    }

    out += "environment {\n";
    let branches = 1 + rng.below(3);
    for branch in 0..branches {
        // The last branch is usually unguarded: with only guarded branches the
        // environment is often stuck, and a stuck environment hands the system a win.
        let guard = if branch + 1 == branches && rng.chance(70) {
            "true".to_string()
        } else {
            match rng.below(3) {
                0 => format!("u == o{}", rng.below(outputs)),
                1 => atom(&mut rng, &inputs),
                _ => format!("u == o{} && {}", rng.below(outputs), atom(&mut rng, &inputs)),
            }
        };
        let mut updates = Vec::new();
        for (index, input) in inputs.iter().enumerate() {
            if rng.chance(60) || updates.is_empty() && index + 1 == inputs.len() {
                updates.push(update(&mut rng, input));
            }
        }
        out += &format!("  when {guard}: {}\n", updates.join(" && "));
    }
    out += "}\n\n";

    // Mostly "choosing o_k is bad where this atom holds", for most letters: the
    // system then has to know the atoms, so the sensor model matters.
    let mut bad = Vec::new();
    for letter in 0..outputs {
        let condition = atom(&mut rng, &inputs);
        if rng.chance(80) {
            // Checked only right after the system's move: otherwise the environment
            // decides it by moving the inputs, whatever the system knows.
            bad.push(format!("turn == environment && u == o{letter} && {condition}"));
        }
    }
    if bad.is_empty() || rng.chance(20) {
        bad.push(atom(&mut rng, &inputs));
    }
    let spec = bad.join(" || ");
    out += &format!("always not ({spec})\n");
    out
}

/// `x == v` for a random value of the input's domain.
fn value_atom(rng: &mut SplitMix64, input: &Input) -> String {
    match input.kind {
        Kind::Bool => {
            if rng.chance(50) {
                input.name.clone()
            } else {
                format!("!{}", input.name)
            }
        }
        Kind::Enum(n) => format!("{} == {}_{}", input.name, enum_prefix(input), rng.below(n)),
        Kind::Int => format!("{} == {}", input.name, rng.below(4)),
    }
}

fn enum_prefix(input: &Input) -> String {
    // Inputs are named i<k>; their enums' values e<k>_<j>.
    format!("e{}", &input.name[1..])
}

/// A random atom over the inputs.
fn atom(rng: &mut SplitMix64, inputs: &[Input]) -> String {
    let input = &inputs[rng.below(inputs.len())];
    atom_for(rng, input, inputs)
}

/// A random atom mentioning `input` (and perhaps another int input).
fn atom_for(rng: &mut SplitMix64, input: &Input, inputs: &[Input]) -> String {
    match input.kind {
        Kind::Bool => value_atom(rng, input),
        Kind::Enum(n) => {
            let op = if rng.chance(70) { "==" } else { "!=" };
            format!("{} {op} {}_{}", input.name, enum_prefix(input), rng.below(n))
        }
        Kind::Int => {
            let op = ["<=", ">=", "==", "<", ">", "!="][rng.below(6)];
            let other = inputs.iter().find(|i| i.kind == Kind::Int && i.name != input.name);
            match other {
                Some(other) if rng.chance(30) => {
                    format!("{} + {} {op} {}", input.name, other.name, rng.below(7))
                }
                _ => format!("{} {op} {}", input.name, rng.below(4)),
            }
        }
    }
}

/// A predicate sensor over the inputs, perhaps with a condition.
fn predicate_sensor(rng: &mut SplitMix64, inputs: &[Input], name: &str) -> String {
    let input = &inputs[rng.below(inputs.len())];
    // A bool input is itself an atom; `!b` is not one (E0119).
    let predicate = match input.kind {
        Kind::Bool => input.name.clone(),
        _ => atom_for(rng, input, inputs),
    };
    if rng.chance(40) {
        format!("sensor {name}: {predicate} when {}\n", atom(rng, inputs))
    } else {
        format!("sensor {name}: {predicate}\n")
    }
}

/// A random update of one input (the frame rule keeps the others).
fn update(rng: &mut SplitMix64, input: &Input) -> String {
    let x = &input.name;
    match input.kind {
        Kind::Bool => match rng.below(4) {
            0 => format!("({x}' <=> !{x})"),
            1 => format!("{x}'"),
            2 => format!("({x}' || {x})"),
            _ => format!("({x}' || !{x}')"),
        },
        Kind::Enum(n) => match rng.below(3) {
            0 => format!("{x}' == {}_{}", enum_prefix(input), rng.below(n)),
            1 => format!("{x}' != {x}"),
            _ => format!("{x}' != {}_{}", enum_prefix(input), rng.below(n)),
        },
        // Some of these leave the range (x' == x + 1 at 3): then that move is not a
        // transition, which is part of what is being tested.
        Kind::Int => match rng.below(5) {
            0 => format!("{x}' == {x} + 1"),
            1 => format!("{x}' == {x} - 1"),
            2 => format!("{x}' >= {x}"),
            3 => format!("{x}' <= {}", 1 + rng.below(3)),
            _ => format!("{x}' == 3 - {x}"),
        },
    }
}
