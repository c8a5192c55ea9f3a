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
/// same game up to these changes (for one set of `features`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Variant {
    /// Replace every `observe` line by `observe x always`.
    pub all_observed: bool,
    /// Add one more predicate sensor.
    pub extra_sensor: bool,
    /// Language features the base generator leaves out.
    pub features: Features,
}

/// Language features beyond the base generator's, so that the differential tests reach
/// the code that handles them. With every feature off the games are the base games;
/// a feature that is on draws more random numbers, so it changes the rest of the game
/// too (but never depends on `all_observed` or `extra_sensor`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Features {
    /// `turn` in `init`: mostly `turn == environment` (the environment moves first),
    /// sometimes `turn == system` or a disjunction that lets either player start; and
    /// specs of the form `turn == system && ...`.
    pub turn_in_init: bool,
    /// A second output `v: Side`, sometimes a third `w: Flag`: Σ is their product.
    pub more_outputs: bool,
    /// At least two inputs of one enum `Colour`, compared with each other (`i0 == i1`,
    /// `i0' == i1`, `i0' != i1'`).
    pub enum_atoms: bool,
    /// `define`s, used in sensor conditions, environment guards and updates (primed, so
    /// the frame rule sees through them) and in the spec.
    pub defines: bool,
    /// `environment F` instead of the block: no frame rule, each input kept by an
    /// explicit `x' == x` or left free.
    pub plain_environment: bool,
    /// A `system` block with two to four `allow` clauses (several for one letter are
    /// conjoined), so that some states may allow no letter at all.
    pub several_allows: bool,
    /// `int` ranges of five to eight values, some with a negative lower bound, instead
    /// of `int[0..3]`.
    pub wide_ranges: bool,
    /// Formulas whose meaning depends on deciding what they mention before folding
    /// constants (issue 25): environment updates with a conjunct that is true but
    /// mentions another input primed (`(UPDATE || true)`, `!(UPDATE && false)`,
    /// `k * (x' - x) == 0` with `const k = 1 - 1`, `0 * (x' + x) <= 0`), which the
    /// frame rule must then not keep, and `(turn == environment || true)` in `init`,
    /// which mentions the turn, so `turn == system` must not be added.
    pub folding: bool,
    /// System updates (docs/semantics.md, "System updates"): a counter `c: int[0..2]`,
    /// always observed, that `when` clauses of the system block step, reset or set from
    /// the letter chosen (a step past 2 makes the letter unavailable), and that the
    /// environment keeps; guards and the spec read it. And a flag `h`, mostly hidden,
    /// that the system's moves set and the environment sometimes clears.
    pub system_updates: bool,
    /// A reach goal (issue 27): `eventually` one or two atoms over the inputs,
    /// sometimes only in the system's turn, beside the safety part.
    pub reach: bool,
    /// A recurrence goal, drawn as the reach goal is: `always eventually` (instead of
    /// `eventually`, which it takes precedence over).
    pub recurrence: bool,
    /// A persistence goal, drawn as the reach goal is: `eventually always` (instead of
    /// the other two).
    pub persistence: bool,
}

impl Features {
    /// Every feature at once.
    pub const ALL: Features = Features {
        turn_in_init: true,
        more_outputs: true,
        enum_atoms: true,
        defines: true,
        plain_environment: true,
        several_allows: true,
        wide_ranges: true,
        // Left out so that the `all_features` games stay the games their families'
        // allowances were measured on: a feature that is on draws more numbers.
        folding: false,
        system_updates: false,
        reach: false,
        recurrence: false,
        persistence: false,
    };
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Bool,
    Enum(usize),
    /// The shared enum `Colour`, so that two inputs can be compared.
    Colour,
    Int {
        lo: i64,
        hi: i64,
    },
}

/// The values of `Colour`: names no other enum uses.
const COLOURS: [&str; 3] = ["red", "green", "blue"];

#[derive(Clone)]
struct Input {
    name: String,
    kind: Kind,
}

/// An output other than `u`: its name, the prefix of its values and their number.
struct Output {
    name: &'static str,
    prefix: &'static str,
    values: usize,
}

/// The generated game for `seed`, as psg source.
pub fn random_game(seed: u64) -> String {
    random_game_variant(seed, Variant::default())
}

/// The game for `seed`, changed as `variant` says.
pub fn random_game_variant(seed: u64, variant: Variant) -> String {
    let features = variant.features;
    let mut rng = SplitMix64::new(seed);
    let outputs = 2 + rng.below(2);
    let mut inputs: Vec<Input> = (0..1 + rng.below(3))
        .map(|i| Input {
            name: format!("i{i}"),
            kind: match rng.below(if features.enum_atoms { 4 } else { 3 }) {
                0 => Kind::Bool,
                1 => Kind::Enum(2 + rng.below(2)),
                2 => int_kind(&mut rng, features),
                _ => Kind::Colour,
            },
        })
        .collect();
    if features.enum_atoms {
        // Two inputs of `Colour` at least, so that enum-to-enum atoms can be drawn.
        while inputs.iter().filter(|input| input.kind == Kind::Colour).count() < 2 {
            match inputs.iter_mut().find(|input| input.kind != Kind::Colour) {
                Some(input) => input.kind = Kind::Colour,
                None => inputs.push(Input { name: format!("i{}", inputs.len()), kind: Kind::Colour }),
            }
        }
    }
    let mut others = Vec::new();
    if features.more_outputs {
        others.push(Output { name: "v", prefix: "p", values: 2 });
        if rng.chance(30) {
            others.push(Output { name: "w", prefix: "f", values: 2 });
        }
    }

    let mut out = format!("game random_{seed}\n\n");
    out += &format!("enum Out {{ {} }}\n", (0..outputs).map(|k| format!("o{k}")).collect::<Vec<_>>().join(", "));
    for other in &others {
        let values: Vec<String> = (0..other.values).map(|k| format!("{}{k}", other.prefix)).collect();
        out += &format!("enum {} {{ {} }}\n", enum_name(other), values.join(", "));
    }
    if inputs.iter().any(|input| input.kind == Kind::Colour) {
        out += &format!("enum Colour {{ {} }}\n", COLOURS.join(", "));
    }
    if features.folding {
        // Zero, but only once evaluated: the factor of a product that cancels.
        out += "const k = 1 - 1\n";
    }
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
            Kind::Colour => "Colour".to_string(),
            Kind::Int { lo, hi } => format!("int[{lo}..{hi}]"),
        };
        out += &format!("input {}: {ty}\n", input.name);
    }
    if features.system_updates {
        out += "input c: int[0..2]\ninput h: bool\n";
    }
    out += "output u: Out\n";
    for other in &others {
        out += &format!("output {}: {}\n", other.name, enum_name(other));
    }
    out += "\n";

    // A definition over current inputs, used below where a formula over them may go.
    let define = features.defines.then(|| {
        let body = match rng.below(3) {
            0 => format!("{} || {}", atom(&mut rng, &inputs), atom(&mut rng, &inputs)),
            1 => format!("{} && {}", atom(&mut rng, &inputs), atom(&mut rng, &inputs)),
            _ => format!("!({})", atom(&mut rng, &inputs)),
        };
        out += &format!("define d0 = {body}\n\n");
        "d0".to_string()
    });

    let mut always = Vec::new();
    for input in &inputs {
        let sensor = match rng.below(3) {
            0 => "always".to_string(),
            1 => "never".to_string(),
            _ => match &define {
                Some(name) if rng.chance(30) => format!("when {name}"),
                _ => format!("when {}", atom(&mut rng, &inputs)),
            },
        };
        // Which inputs are always observed in the base game decides the system guard
        // below, so that every variant draws the same game.
        if sensor == "always" {
            always.push(input.clone());
        }
        let sensor = if variant.all_observed { "always".to_string() } else { sensor };
        out += &format!("observe {} {sensor}\n", input.name);
    }
    if features.system_updates {
        let flag = match rng.below(3) {
            0 => "always",
            1 => "never",
            _ => "when c >= 1",
        };
        let flag = if variant.all_observed { "always" } else { flag };
        out += &format!("observe c always\nobserve h {flag}\n");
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
        // With `turn` in init every input is pinned: otherwise a game whose environment
        // moves first is mostly lost at once, to a `turn == environment` spec.
        if features.turn_in_init || rng.chance(50) {
            init.push(value_atom(&mut rng, input));
        }
    }
    init.push(format!("u == o{}", rng.below(outputs)));
    if features.system_updates {
        init.push(format!("c == {}", rng.below(2)));
        init.push("!h".to_string());
    }
    for other in &others {
        // Sometimes free: then the initial states differ in an observed output.
        if rng.chance(70) {
            init.push(format!("{} == {}{}", other.name, other.prefix, rng.below(other.values)));
        }
    }
    if features.turn_in_init {
        let first = &inputs[rng.below(inputs.len())];
        init.push(match rng.below(6) {
            0..=2 => "turn == environment".to_string(),
            3 => "turn == system".to_string(),
            4 => "turn != system".to_string(),
            // Either player may move first, depending on an input.
            _ => format!("(turn == system || {})", value_atom(&mut rng, first)),
        });
    }
    if features.folding && rng.chance(40) {
        // Mentions the turn, so either player may move first.
        init.push(
            if rng.chance(50) { "(turn == environment || true)" } else { "!(turn == system && false)" }.to_string(),
        );
    }
    out += &format!("init {}\n\n", init.join(" && "));

    let mut system_block = String::new();
    if features.several_allows {
        system_block = several_allows(&mut rng, outputs, &others, &always);
    } else if rng.chance(30) {
        let letter = rng.below(outputs);
        // Guards may read outputs and always-observed inputs only (E0108). Which
        // inputs are always observed depends on `variant`, so the choice of guard is
        // drawn the same way in every variant and falls back to an output guard.
        let pick = rng.below(inputs.len());
        let want_input = rng.chance(50);
        let input_guard = atom_for(&mut rng, &inputs[pick], &inputs);
        let output_guard = format!("u != o{}", rng.below(outputs));
        let guard =
            if want_input && mentions_only(&input_guard, &always, &inputs) { input_guard } else { output_guard };
        system_block = format!("system {{\n  allow u == o{letter} when {guard}\n}}\n\n");
    }
    if features.system_updates {
        let mut lines = system_block
            .strip_prefix("system {\n")
            .and_then(|rest| rest.strip_suffix("}\n\n"))
            .map_or_else(String::new, str::to_string);
        lines += &system_updates(&mut rng, outputs, &always, &inputs);
        system_block = format!("system {{\n{lines}}}\n\n");
    }
    out += &system_block;

    let mut branches_text = Vec::new();
    let branches = 1 + rng.below(3);
    for branch in 0..branches {
        // The last branch is usually unguarded: with only guarded branches the
        // environment is often stuck, and a stuck environment hands the system a win.
        // The features' games more so: their guards on other outputs and their
        // environment-first starts made most of their realizable games such wins.
        let unguarded = if features == Features::default() { 70 } else { 90 };
        let guard = if branch + 1 == branches && rng.chance(unguarded) {
            "true".to_string()
        } else {
            let kinds = 3 + usize::from(define.is_some()) + usize::from(!others.is_empty());
            match rng.below(kinds) {
                0 => format!("u == o{}", rng.below(outputs)),
                1 => atom(&mut rng, &inputs),
                2 => format!("u == o{} && {}", rng.below(outputs), atom(&mut rng, &inputs)),
                3 if define.is_some() => {
                    let name = define.clone().unwrap_or_default();
                    if rng.chance(50) {
                        name
                    } else {
                        format!("!{name}")
                    }
                }
                _ => output_atom(&mut rng, &others),
            }
        };
        let mut updates = Vec::new();
        let mut updated = vec![false; inputs.len()];
        for (index, input) in inputs.iter().enumerate() {
            if rng.chance(60) || updates.is_empty() && index + 1 == inputs.len() {
                updates.push(update(&mut rng, input, &inputs));
                updated[index] = true;
            }
        }
        if features.folding && rng.chance(40) {
            updates.push(folding_conjunct(&mut rng, &inputs));
        }
        if let Some(name) = &define {
            // Through the definition, the branch primes the inputs it mentions.
            if rng.chance(25) {
                updates.push(if rng.chance(50) { format!("{name}'") } else { format!("!{name}'") });
            }
        }
        if features.system_updates {
            // The environment may clear the flag the system sets; the plain form has
            // no frame rule, so it keeps the flag explicitly otherwise.
            if rng.chance(30) {
                updates.push("!h'".to_string());
            } else if features.plain_environment {
                updates.push("(h' <=> h)".to_string());
            }
        }
        if features.plain_environment {
            // No frame rule: an input is kept only if the formula says so.
            for (input, _) in inputs.iter().zip(&updated).filter(|(_, &updated)| !updated) {
                if rng.chance(85) {
                    updates.push(keep(input));
                }
            }
            let mut conjuncts = if guard == "true" { Vec::new() } else { vec![guard] };
            conjuncts.extend(updates);
            branches_text.push(format!("({})", conjuncts.join(" && ")));
        } else {
            branches_text.push(format!("  when {guard}: {}\n", updates.join(" && ")));
        }
    }
    if features.plain_environment {
        out += &format!("environment {}\n\n", branches_text.join(" || "));
    } else {
        out += &format!("environment {{\n{}}}\n\n", branches_text.concat());
    }

    // Mostly "choosing o_k is bad where this atom holds", for most letters: the
    // system then has to know the atoms, so the sensor model matters.
    let mut bad = Vec::new();
    for letter in 0..outputs {
        let condition = match &define {
            Some(name) if rng.chance(35) => name.clone(),
            _ => atom(&mut rng, &inputs),
        };
        if rng.chance(80) {
            // Checked only right after the system's move: otherwise the environment
            // decides it by moving the inputs, whatever the system knows.
            let also = if !others.is_empty() && rng.chance(30) {
                format!(" && {}", output_atom(&mut rng, &others))
            } else {
                String::new()
            };
            bad.push(format!("turn == environment && u == o{letter}{also} && {condition}"));
        }
    }
    if let Some(v) = others.first() {
        // The other outputs must follow the inputs too, or the system could escape the
        // conditions above through them and its knowledge would rarely matter.
        for value in 0..v.values {
            if rng.chance(60) {
                let condition = atom(&mut rng, &inputs);
                bad.push(format!("turn == environment && {} == {}{value} && {condition}", v.name, v.prefix));
            }
        }
    }
    if features.turn_in_init && rng.chance(25) {
        // As in the model of issue 12: bad when the environment has moved and left an
        // output the system chose before (or at the start) where an atom holds.
        bad.push(format!("turn == system && u == o{} && {}", rng.below(outputs), atom(&mut rng, &inputs)));
    }
    if features.system_updates {
        // Where the counter ends up must matter: bad after some letter at some count,
        // and sometimes with the flag up.
        for _ in 0..1 + rng.below(2) {
            bad.push(format!("turn == environment && u == o{} && c == {}", rng.below(outputs), rng.below(3)));
        }
        if rng.chance(50) {
            bad.push(format!("turn == environment && h && u == o{}", rng.below(outputs)));
        }
    }
    if bad.is_empty() || rng.chance(20) {
        bad.push(atom(&mut rng, &inputs));
    }
    let spec = bad.join(" || ");
    out += &format!("always not ({spec})\n");
    if features.reach || features.recurrence || features.persistence {
        let mut goal = atom(&mut rng, &inputs);
        if rng.chance(40) {
            let join = if rng.chance(50) { "&&" } else { "||" };
            goal = format!("{goal} {join} {}", atom(&mut rng, &inputs));
        }
        if rng.chance(20) {
            goal = format!("turn == system && ({goal})");
        }
        let keyword = if features.persistence {
            "eventually always"
        } else if features.recurrence {
            "always eventually"
        } else {
            "eventually"
        };
        out += &format!("{keyword} {goal}\n");
    }
    out
}

/// The system block's lines for [`Features::system_updates`]: an allow clause on the
/// counter sometimes, and one to three updates of `c` by the letter chosen, the
/// counter itself and always-observed inputs (the only inputs an update may read).
fn system_updates(rng: &mut SplitMix64, outputs: usize, always: &[Input], inputs: &[Input]) -> String {
    let mut lines = String::new();
    if rng.chance(40) {
        lines += &format!("  allow u == o{} when c <= {}\n", rng.below(outputs), rng.below(2));
    }
    for _ in 0..1 + rng.below(3) {
        let condition = match rng.below(4) {
            0 | 1 => format!("u == o{}", rng.below(outputs)),
            2 => format!("u != o{} && c >= 1", rng.below(outputs)),
            _ => {
                // An always-observed input of the base game, if there is one.
                match always.first() {
                    Some(input) => {
                        let read = atom_for(rng, input, inputs);
                        if mentions_only(&read, always, inputs) {
                            format!("u == o{} && {read}", rng.below(outputs))
                        } else {
                            "true".to_string()
                        }
                    }
                    None => "true".to_string(),
                }
            }
        };
        let value = match rng.below(4) {
            0 | 1 => "c + 1".to_string(),
            2 => rng.below(3).to_string(),
            _ => format!("(if u == o{} then 2 - c else 0)", rng.below(outputs)),
        };
        lines += &format!("  when {condition}: c' == {value}\n");
    }
    // The flag, set from the letter and the counter (an unbounded-by-range Boolean may
    // be hidden and read anything).
    let flag = match rng.below(3) {
        0 => "!h".to_string(),
        1 => format!("c == {}", rng.below(3)),
        _ => "true".to_string(),
    };
    lines += &format!("  when u == o{}: h' <=> {flag}\n", rng.below(outputs));
    lines
}

fn enum_name(output: &Output) -> &'static str {
    match output.name {
        "v" => "Side",
        _ => "Flag",
    }
}

/// An `int` range: `0..3` in the base games, five to eight values otherwise.
fn int_kind(rng: &mut SplitMix64, features: Features) -> Kind {
    if features.wide_ranges {
        let lo = [-3, -1, 0, 2][rng.below(4)];
        Kind::Int { lo, hi: lo + 4 + rng.below(4) as i64 }
    } else {
        Kind::Int { lo: 0, hi: 3 }
    }
}

/// The number of values of an int range.
fn width(lo: i64, hi: i64) -> usize {
    (hi - lo + 1) as usize
}

/// `v == p1` (or `!=`) for one of the outputs other than `u`.
fn output_atom(rng: &mut SplitMix64, others: &[Output]) -> String {
    let other = &others[rng.below(others.len())];
    let op = if rng.chance(70) { "==" } else { "!=" };
    format!("{} {op} {}{}", other.name, other.prefix, rng.below(other.values))
}

/// Whether every input `text` names is among `allowed` (names are tokens `i<k>`).
fn mentions_only(text: &str, allowed: &[Input], inputs: &[Input]) -> bool {
    let tokens: Vec<&str> = text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).collect();
    inputs
        .iter()
        .filter(|input| tokens.contains(&input.name.as_str()))
        .all(|input| allowed.iter().any(|a| a.name == input.name))
}

/// A system block of two to four `allow` clauses over every output, each guard over
/// outputs and the inputs in `always` (E0108).
fn several_allows(rng: &mut SplitMix64, outputs: usize, others: &[Output], always: &[Input]) -> String {
    let mut clauses = String::new();
    for _ in 0..2 + rng.below(3) {
        // Mostly one value of u: `u != o1 when G` restricts every other letter, and
        // with several such clauses the system is mostly stuck.
        let letters = match rng.below(if others.is_empty() { 5 } else { 7 }) {
            0..=3 => format!("u == o{}", rng.below(outputs)),
            4 => format!("u != o{}", rng.below(outputs)),
            5 => output_atom(rng, others),
            _ => format!("u == o{} && {}", rng.below(outputs), output_atom(rng, others)),
        };
        let output_guard = |rng: &mut SplitMix64| {
            if !others.is_empty() && rng.chance(30) {
                output_atom(rng, others)
            } else {
                let op = if rng.chance(70) { "!=" } else { "==" };
                format!("u {op} o{}", rng.below(outputs))
            }
        };
        let guard = match rng.below(3) {
            _ if always.is_empty() => output_guard(rng),
            0 => output_guard(rng),
            1 => atom(rng, always),
            _ => format!("{} && {}", output_guard(rng), atom(rng, always)),
        };
        clauses += &format!("  allow {letters} when {guard}\n");
    }
    format!("system {{\n{clauses}}}\n\n")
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
        Kind::Colour => format!("{} == {}", input.name, COLOURS[rng.below(COLOURS.len())]),
        Kind::Int { lo, hi } => format!("{} == {}", input.name, lo + rng.below(width(lo, hi)) as i64),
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

/// Another input of `Colour` than `input`, if there is one.
fn colour_partner<'a>(rng: &mut SplitMix64, input: &Input, inputs: &'a [Input]) -> Option<&'a Input> {
    let partners: Vec<&Input> =
        inputs.iter().filter(|other| other.kind == Kind::Colour && other.name != input.name).collect();
    (!partners.is_empty()).then(|| partners[rng.below(partners.len())])
}

/// A random atom mentioning `input` (and perhaps another int or `Colour` input).
fn atom_for(rng: &mut SplitMix64, input: &Input, inputs: &[Input]) -> String {
    match input.kind {
        Kind::Bool => value_atom(rng, input),
        Kind::Enum(n) => {
            let op = if rng.chance(70) { "==" } else { "!=" };
            format!("{} {op} {}_{}", input.name, enum_prefix(input), rng.below(n))
        }
        Kind::Colour => {
            let op = if rng.chance(60) { "==" } else { "!=" };
            match colour_partner(rng, input, inputs) {
                Some(other) if rng.chance(60) => format!("{} {op} {}", input.name, other.name),
                _ => format!("{} {op} {}", input.name, COLOURS[rng.below(COLOURS.len())]),
            }
        }
        Kind::Int { lo, hi } => {
            let op = ["<=", ">=", "==", "<", ">", "!="][rng.below(6)];
            let other = inputs.iter().find(|i| matches!(i.kind, Kind::Int { .. }) && i.name != input.name);
            match other {
                Some(other) if rng.chance(30) => {
                    let Kind::Int { lo: other_lo, hi: other_hi } = other.kind else { unreachable!() };
                    let sum = lo + other_lo + rng.below(width(lo, hi) + width(other_lo, other_hi) - 1) as i64;
                    format!("{} + {} {op} {sum}", input.name, other.name)
                }
                _ => format!("{} {op} {}", input.name, lo + rng.below(width(lo, hi)) as i64),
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

/// `x' == x`: the input keeps its value (for the plain environment, which has no frame
/// rule).
fn keep(input: &Input) -> String {
    let x = &input.name;
    match input.kind {
        Kind::Bool => format!("({x}' <=> {x})"),
        _ => format!("{x}' == {x}"),
    }
}

/// A random update of one input (the frame rule keeps the others in the block form).
fn update(rng: &mut SplitMix64, input: &Input, inputs: &[Input]) -> String {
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
        Kind::Colour => {
            let colour = COLOURS[rng.below(COLOURS.len())];
            match (rng.below(4), colour_partner(rng, input, inputs)) {
                (0, Some(other)) => format!("{x}' == {}", other.name),
                // The partner's next value: in the block form this primes the partner
                // too, so the frame rule no longer keeps it.
                (1, Some(other)) => format!("{x}' != {}'", other.name),
                (2, _) => format!("{x}' != {x}"),
                _ => format!("{x}' != {colour}"),
            }
        }
        // Some of these leave the range (x' == x + 1 at the top): then that move is not
        // a transition, which is part of what is being tested.
        Kind::Int { lo, hi } => match rng.below(5) {
            0 => format!("{x}' == {x} + 1"),
            1 => format!("{x}' == {x} - 1"),
            2 => format!("{x}' >= {x}"),
            3 => format!("{x}' <= {}", lo + 1 + rng.below(width(lo, hi) - 1) as i64),
            _ => format!("{x}' == {} - {x}", lo + hi),
        },
    }
}

/// A conjunct that is true in every move but mentions an input primed, so that the
/// frame rule does not keep that input: the environment may set it to any value.
fn folding_conjunct(rng: &mut SplitMix64, inputs: &[Input]) -> String {
    let input = &inputs[rng.below(inputs.len())];
    let x = &input.name;
    match (rng.below(4), input.kind) {
        (2, Kind::Int { .. }) => format!("k * ({x}' - {x}) == 0"),
        (3, Kind::Int { .. }) => format!("0 * ({x}' + {x}) <= 0"),
        (0 | 2, _) => format!("({} || true)", update(rng, input, inputs)),
        _ => format!("!({} && false)", update(rng, input, inputs)),
    }
}
