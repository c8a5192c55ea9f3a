//! Controllers as code: for every fast realizable example, the controller written as C
//! (compiled with `cc`), Rust (compiled with `rustc`) and Python (run with `python3`)
//! is fed the observations of simulated runs and must print, step by step, the memory
//! state and letter that psg's own stepping of the certificate's controller gives.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use psg::certify::{Certificate, Evidence};
use psg::codegen::{generate, observation_line, output_line, Language, Stepper};
use psg::engine::{Engine, Limits, Verdict};
use psg::ir::{Formula, Game};
use psg::simulate::{simulate, EnvironmentPolicy, Options};

use super::{psg, root, text};

/// The realizable examples that solve in about a second in the debug profile.
pub const REALIZABLE: [&str; 10] = [
    "examples/paper/example2.psg",
    "examples/setpoint.psg",
    "examples/guarded.psg",
    "examples/threshold.psg",
    "examples/threshold_when.psg",
    "examples/lights.psg",
    "examples/multi_output.psg",
    "examples/proximity.psg",
    "examples/deadline.psg",
    "examples/grid.psg",
];

/// Checks and solves a model; the game and the accepted certificate.
pub fn solved(model: &str) -> (Game, Certificate<Formula>, Verdict) {
    let source = std::fs::read_to_string(root().join(model)).unwrap_or_else(|error| panic!("{model}: {error}"));
    let (_, checked) = psg::check::check_source(&source);
    let game = checked.game.unwrap_or_else(|| panic!("{model} does not check"));
    let mut engine = Engine::new(game, Limits::default());
    let verdict = engine.run();
    let certificate = engine.certificate.clone().unwrap_or_else(|| panic!("{model}: no certificate ({verdict:?})"));
    (engine.game, certificate, verdict)
}

pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-codegen-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("cannot create {}: {error}", dir.display()));
    dir
}

/// The observation lines of three simulated runs (two random seeds, one adversarial),
/// each after a `reset` line, and the lines psg's stepping of the controller gives.
fn runs(game: &Game, certificate: &Certificate<Formula>) -> (String, String) {
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("not realizable") };
    let mut input = String::new();
    let mut expected = String::new();
    for (seed, environment) in
        [(1, EnvironmentPolicy::Random), (2, EnvironmentPolicy::Random), (3, EnvironmentPolicy::Adversarial)]
    {
        let options = Options { steps: 16, seed, environment, ..Options::default() };
        let run = simulate(game, certificate, &options);
        assert!(run.outcome.agrees_with_verdict(), "{}: run {seed} ended {:?}", game.name, run.outcome);
        let mut stepper = Stepper::new(game, controller).expect("the keys resolve");
        input.push_str("reset\n");
        expected.push_str("reset\n");
        for step in &run.steps {
            input.push_str(&observation_line(game, &step.values, step.turn));
            input.push('\n');
            let output = stepper.step(&step.values, step.turn).expect("psg's stepping follows its own run");
            expected.push_str(&output_line(stepper.state.unwrap_or(0), &output));
            expected.push('\n');
        }
    }
    (input, expected)
}

/// What a program prints on stdout for `input`, and its exit code.
fn run_with_status(program: &mut Command, input: &[u8]) -> (String, Option<i32>) {
    let mut child = program
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|error| panic!("cannot run {program:?}: {error}"));
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin is piped");
        stdin.write_all(input).expect("the program reads its input");
    }
    let output = child.wait_with_output().expect("the program ends");
    assert!(output.stderr.is_empty(), "{program:?} wrote to stderr: {}", text(&output.stderr));
    (text(&output.stdout), output.status.code())
}

/// What a program prints for input it answers without an error (exit code 0).
fn run_program(program: &mut Command, input: &str) -> String {
    let (printed, code) = run_with_status(program, input.as_bytes());
    assert_eq!(code, Some(0), "{program:?} failed on\n{input}\nprinting\n{printed}");
    printed
}

fn compile(language: Language, source: &Path, binary: &Path) {
    let output = match language {
        Language::C => Command::new("cc")
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-DPSG_CONTROLLER_MAIN", "-o"])
            .arg(binary)
            .arg(source)
            .output(),
        Language::Rust => Command::new("rustc")
            .args(["--edition", "2021", "--cfg", "psg_controller_main", "-o"])
            .arg(binary)
            .arg(source)
            .output(),
        Language::Python => return,
    }
    .unwrap_or_else(|error| panic!("cannot run the {} compiler: {error}", language.name()));
    assert!(output.status.success(), "{} does not compile:\n{}", source.display(), text(&output.stderr));
}

/// The controller of each of `models` in `language` agrees with psg's stepping; the
/// files go to a scratch directory named after `test` (tests run in parallel).
fn agrees(test: &str, language: Language, models: &[&str]) {
    let dir = scratch(&format!("{test}-{}", language.name()));
    for &model in models {
        let (game, certificate, _) = solved(model);
        let Evidence::Realizable { controller } = &certificate.evidence else { panic!("{model} is not realizable") };
        let code = generate(&game, controller, language).unwrap_or_else(|error| panic!("{model}: {error}"));
        let stem = game.name.clone();
        let extension = match language {
            Language::C => "c",
            Language::Rust => "rs",
            Language::Python => "py",
        };
        let source = dir.join(format!("{stem}.{extension}"));
        std::fs::write(&source, &code).expect("writes the source");
        let binary = dir.join(&stem);
        compile(language, &source, &binary);
        let (input, expected) = runs(&game, &certificate);
        let printed = match language {
            Language::Python => run_program(Command::new("python3").arg(&source), &input),
            _ => run_program(&mut Command::new(&binary), &input),
        };
        assert_eq!(printed, expected, "{model}: the {} controller disagrees with psg on\n{input}", language.name());
        // An observation it was not built for is an error value, not a crash.
        let wrong = input.lines().nth(1).unwrap_or_default().replace("system", "environment");
        let (printed, code) = match language {
            Language::Python => run_with_status(Command::new("python3").arg(&source), format!("{wrong}\n").as_bytes()),
            _ => run_with_status(&mut Command::new(&binary), format!("{wrong}\n").as_bytes()),
        };
        assert!(printed.starts_with("error"), "{model}: {wrong:?} gave {printed:?}");
        assert_eq!(code, Some(1), "{model}: a line answered with an error makes the exit code 1");
    }
}

#[test]
fn generated_c_compiles_and_agrees_with_psg_step_by_step() {
    agrees("examples", Language::C, &REALIZABLE);
}

#[test]
fn generated_rust_compiles_and_agrees_with_psg_step_by_step() {
    // rustc takes a second or two per file in the debug test run, so these five cover
    // what the generators distinguish: a never-observed input (Example 2), a
    // conditional predicate sensor (threshold_when), a conditionally observed real
    // (proximity) and bounded int (grid), several outputs and a bool input
    // (multi_output).
    let models = [
        "examples/paper/example2.psg",
        "examples/threshold_when.psg",
        "examples/proximity.psg",
        "examples/grid.psg",
        "examples/multi_output.psg",
    ];
    agrees("examples", Language::Rust, &models);
}

#[test]
fn generated_python_runs_and_agrees_with_psg_step_by_step() {
    agrees("examples", Language::Python, &REALIZABLE);
}

/// A model whose names are keywords, macros, reserved identifiers or the generator's
/// own names in each language (`psg_turn`, `Turn`, `Option`, `_`, `Self`, `NULL`,
/// `double`, `lambda`, `__init__`, enums `e` and `E`, ...): its controller compiles and
/// steps as psg's in all three, and the C also compiles in GCC's GNU mode, where
/// `linux` is a macro.
#[test]
fn generated_code_compiles_when_model_names_are_reserved_in_the_language() {
    let model = "tests/models/reserved_names.psg";
    for language in [Language::C, Language::Rust, Language::Python] {
        agrees("reserved", language, &[model]);
    }
    let (game, certificate, _) = solved(model);
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("not realizable") };
    let dir = scratch("gnu");
    let source = dir.join("reserved.c");
    std::fs::write(&source, generate(&game, controller, Language::C).expect("generates")).expect("writes");
    let output = Command::new("cc")
        .args(["-std=gnu17", "-Wall", "-Wextra", "-Werror", "-DPSG_CONTROLLER_MAIN", "-o"])
        .arg(dir.join("reserved"))
        .arg(&source)
        .output()
        .expect("runs cc");
    assert!(output.status.success(), "{} does not compile as GNU C:\n{}", source.display(), text(&output.stderr));
}

/// Words that are reserved, predefined or the generator's own somewhere in C (with the
/// headers the file includes and GCC's GNU modes), Rust and Python: written out here,
/// not taken from the generator, so that the test does not share its lists.
const RESERVED: &[&str] = &[
    // C keywords up to C23, GCC's, the headers' macros and functions.
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "_Bool",
    "_Complex",
    "_Generic",
    "_Static_assert",
    "alignas",
    "alignof",
    "constexpr",
    "nullptr",
    "static_assert",
    "thread_local",
    "typeof",
    "asm",
    "NULL",
    "EOF",
    "BUFSIZ",
    "INT64_MAX",
    "stdin",
    "stdout",
    "stderr",
    "errno",
    "linux",
    "unix",
    "free",
    "exit",
    "div",
    "index",
    "printf",
    "strcmp",
    "memset",
    "size_t",
    "int64_t",
    "FILE",
    // Rust keywords and the prelude's names.
    "as",
    "crate",
    "fn",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "self",
    "Self",
    "super",
    "trait",
    "type",
    "unsafe",
    "use",
    "where",
    "async",
    "await",
    "dyn",
    "abstract",
    "become",
    "box",
    "final",
    "macro",
    "override",
    "priv",
    "unsized",
    "virtual",
    "yield",
    "try",
    "gen",
    "Option",
    "Some",
    "None",
    "Result",
    "Ok",
    "Err",
    "Vec",
    "String",
    "Box",
    "Default",
    "Clone",
    "Copy",
    "Debug",
    "str",
    "u8",
    "i64",
    "usize",
    "f64",
    "std",
    "core",
    "fmt",
    // Python keywords.
    "False",
    "True",
    "and",
    "assert",
    "class",
    "def",
    "del",
    "elif",
    "except",
    "finally",
    "from",
    "global",
    "import",
    "is",
    "lambda",
    "nonlocal",
    "or",
    "pass",
    "raise",
    "with",
    "_",
    "__init__",
    "__class__",
    // The generator's own names.
    "psg_turn",
    "psg_observation",
    "psg_step",
    "psg_q",
    "PSG_SYSTEM",
    "main",
    "obs",
    "err",
    "ctl",
    "line",
    "status",
    "is_move",
    "visible",
    "value",
    "Turn",
    "Observation",
    "Output",
    "Controller",
    "StepError",
    "Rational",
    "Reading",
    "Q",
    "gcd",
    "norm",
    "q",
    "of",
    "add",
    "mul",
    "cmp",
    "valid",
    "number",
    "EDGES",
    "LETTERS",
    "sys",
    "re",
    "Fraction",
    "dataclass",
    "Optional",
    "Union",
    "m_x",
    "m_",
];

/// A model with every word of [`RESERVED`] and of Python's own keyword list as a model
/// name, in turn a predicate sensor (a field of the observation, read by the keys, as
/// an input is), an enum type and an enum value: its controller compiles and steps as
/// psg's in C, Rust and Python. (Sensors rather than inputs: a hundred observed inputs
/// take the engines minutes; every sensor here reads one predicate.)
#[test]
fn generated_code_compiles_when_every_reserved_word_is_a_model_name() {
    let python = Command::new("python3")
        .args(["-c", "import keyword; print(' '.join(keyword.kwlist + keyword.softkwlist))"])
        .output()
        .expect("runs python3");
    let mut words: Vec<String> = RESERVED.iter().map(|word| word.to_string()).collect();
    words.extend(text(&python.stdout).split_whitespace().map(str::to_string));
    // Names psg itself reserves cannot be model names; each word is used once (enum
    // values share one namespace with every other name).
    let mut seen = std::collections::BTreeSet::new();
    words.retain(|word| !psg::syntax::lexer::KEYWORDS.contains(&word.as_str()) && seen.insert(word.clone()));
    let (mut sensors, mut enums, mut values) = (Vec::new(), Vec::new(), Vec::new());
    for (index, word) in words.iter().enumerate() {
        match index % 3 {
            0 => sensors.push(word.clone()),
            1 => enums.push(word.clone()),
            _ => values.push(word.clone()),
        }
    }
    let mut model = String::from("game keywords\n\nenum Dir { go_up, go_down }\n");
    for (index, ty) in enums.iter().enumerate() {
        model.push_str(&format!("enum {ty} {{ value_of_{index} }}\n"));
    }
    model.push_str(&format!("enum Words {{ {} }}\n\n", values.join(", ")));
    model.push_str("input position: real\ninput word: Words\noutput dir: Dir\n\n");
    model.push_str("observe position always\nobserve word always\n");
    for sensor in &sensors {
        model.push_str(&format!("sensor {sensor}: position >= 2\n"));
    }
    model.push_str(&format!("\ninit position == 2 && dir == go_down && word == {}\n\n", values[0]));
    model.push_str("environment {\n  when dir == go_up: position' == position + 1\n  when dir == go_down: position' == position - 1\n}\n\n");
    model.push_str("always not (position <= 0 || position >= 4)\n");
    let dir = scratch("keywords-model");
    let path = dir.join("keywords.psg");
    std::fs::write(&path, &model).expect("writes the model");
    let (_, checked) = psg::check::check_source(&model);
    assert!(!checked.has_errors(), "the model does not check: {:?}\n{model}", checked.diagnostics);
    let path = path.display().to_string();
    for language in [Language::C, Language::Rust, Language::Python] {
        agrees("keywords", language, &[&path]);
    }
}

/// Exactness on a boundary: Example 2's controller decides `x < 7` by exact rationals,
/// where 7 - 10⁻¹⁸ (not representable apart from 7 in a double) is still below 7.
#[test]
fn generated_c_decides_facts_exactly_on_boundaries() {
    let (game, certificate, _) = solved("examples/paper/example2.psg");
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("not realizable") };
    let dir = scratch("exact");
    let source = dir.join("room.c");
    std::fs::write(&source, generate(&game, controller, Language::C).expect("generates")).expect("writes");
    let binary = dir.join("room");
    compile(Language::C, &source, &binary);
    // From x = 4 (right), x = 6 (right), then x just below 7 or exactly 7: the
    // controller tells them apart as psg does (x < 7 is a predicate of its keys).
    let below = "4 right system\n4 right environment\n6 right system\n6 right environment\n6999999999999999999/1000000000000000000 right system\n";
    let at = "4 right system\n4 right environment\n6 right system\n6 right environment\n7 right system\n";
    let (below, at) = (run_program(&mut Command::new(&binary), below), run_program(&mut Command::new(&binary), at));
    assert_ne!(below.lines().last(), at.lines().last(), "x = 7 - 1e-18 and x = 7 look alike:\n{below}\n{at}");
}

#[test]
fn psg_solve_emit_controller_writes_each_language() {
    let dir = scratch("cli");
    for language in ["c", "rust", "python"] {
        let out = dir.join(format!("room.{language}"));
        let output =
            psg(&["solve", "examples/paper/example2.psg", "--emit-controller", language, &out.display().to_string()]);
        assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
        let code = std::fs::read_to_string(&out).expect("the controller is written");
        assert!(code.contains("`room`"), "the header names the model:\n{code}");
        assert!(code.contains("x < 7"), "the header gives the memory states' formulas:\n{code}");
    }
    let output = psg(&["solve", "examples/paper/example2.psg", "--emit-controller", "cobol", "x"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(text(&output.stderr).contains("unknown language"));
}

/// Builds the driver of `model`'s controller in each language: how to run each.
fn drivers(test: &str, model: &str) -> Vec<(Language, Command)> {
    let (game, certificate, _) = solved(model);
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("{model} is not realizable") };
    let mut programs = Vec::new();
    for language in [Language::C, Language::Rust, Language::Python] {
        let dir = scratch(&format!("{test}-{}", language.name()));
        let source = dir.join(format!("{}.{}", game.name, language.name()));
        std::fs::write(&source, generate(&game, controller, language).expect("generates")).expect("writes");
        let binary = dir.join(&game.name);
        compile(language, &source, &binary);
        programs.push((
            language,
            match language {
                Language::Python => {
                    let mut command = Command::new("python3");
                    command.arg(&source);
                    command
                }
                _ => Command::new(&binary),
            },
        ));
    }
    programs
}

/// Each driver prints `expected` for `input`, with exit code `code`.
fn all_print(programs: &mut [(Language, Command)], input: &[u8], expected: &str, code: i32) {
    for (language, program) in programs.iter_mut() {
        let (printed, status) = run_with_status(program, input);
        assert_eq!(printed, expected, "the {} driver", language.name());
        assert_eq!(status, Some(code), "the {} driver's exit code", language.name());
    }
}

/// The drivers read one grammar of lines (docs/codegen.md) and answer odd lines
/// alike, message for message: blank lines, CRLF, tabs, `reset` among blanks, extra
/// and missing fields, `+2`, `1e5`, an Arabic-Indic digit, a no-break space, `3/2` in
/// an int field, `3/0`, a numerator past 64 bits, `.5`, `5.`, a NUL byte, a line longer
/// than C's old 4,095-byte buffer (one observation, not two), a line of exactly
/// `MAX_LINE` bytes, one byte more (one error, the next line read as usual), and a
/// last line without a newline. Any error makes the exit code 1.
#[test]
fn drivers_read_odd_lines_alike() {
    use psg::codegen::MAX_LINE;
    // examples/grid.psg: fields x y t (observed when y >= 1) u turn.
    let mut programs = drivers("lines", "examples/grid.psg");
    let mut input: Vec<u8> = Vec::new();
    let mut expected = String::new();
    let mut line = |input_line: &[u8], answer: &str| {
        input.extend_from_slice(input_line);
        input.push(b'\n');
        if !answer.is_empty() {
            expected.push_str(answer);
            expected.push('\n');
        }
    };
    line(b"2 0 - north system", "0 north");
    let mut long = vec![b'0'; 5000];
    long.extend_from_slice(b"2 0\t- north environment");
    long.extend(std::iter::repeat_n(b' ', 5000));
    line(&long, "1 wait");
    line(b"", "");
    line(b"  \t ", "");
    line(b"\r", "");
    let x = "error field 1 (x): expected a number (3, -1.5 or 7/3)";
    line(b"2 0 - north system extra", "error expected 5 fields, found 6");
    line(b"2 0", "error expected 5 fields, found 2");
    line(b"+2 0 - north system", x);
    line(b"1e5 0 - north system", x);
    line(".5 0 - north system".as_bytes(), x);
    line(b"5. 0 - north system", x);
    line(b"-3/-2 0 - north system", x);
    line("\u{662} 0 - north system".as_bytes(), x);
    line("2\u{a0}0 - north system".as_bytes(), "error expected 5 fields, found 4");
    line(b"3/2 0 - north system", "error invalid observation");
    line(b"3/0 0 - north system", "error field 1 (x): zero denominator");
    line(
        b"99999999999999999999 0 - north system",
        "error field 1 (x): number does not fit 64-bit numerator and denominator",
    );
    line(b"2 0 - North system", "error field 4 (u): expected one of north, northeast, northwest");
    line(b"2 0 - north sys", "error field 5 (turn): expected system or environment");
    line(b"2 0 x north system", "error field 3 (t): expected a number (3, -1.5 or 7/3) or -");
    line(b"2 0 - north system\0", "error field 5 (turn): expected system or environment");
    line(b" reset \r", "reset");
    line(b"2 0 - north system\r", "0 north");
    line(&vec![b'x'; MAX_LINE + 1], &format!("error line longer than {MAX_LINE} bytes"));
    line(b"reset", "reset");
    let mut exact = b"2 0 - north system".to_vec();
    exact.resize(MAX_LINE, b' ');
    line(&exact, "0 north");
    input.extend_from_slice(b"2 0 - north environment");
    expected.push_str("1 wait\n");
    all_print(&mut programs, &input, &expected, 1);
    all_print(&mut programs, b"2 0 - north system\n2 0 - north environment\n", "0 north\n1 wait\n", 0);
}

/// Bool fields and predicate sensors have their own messages, the same in each driver.
#[test]
fn drivers_name_bool_and_sensor_fields_alike() {
    // examples/multi_output.psg: x y windy h v turn.
    let mut programs = drivers("bool", "examples/multi_output.psg");
    all_print(
        &mut programs,
        b"2 2 yes east north system\n2 2 false east north system\n",
        "error field 3 (windy): expected true or false\n0 (east,north)\n",
        1,
    );
    // examples/threshold_when.psg: x high (reports when x <= 4) u turn.
    let mut programs = drivers("sensor", "examples/threshold_when.psg");
    all_print(&mut programs, b"4 maybe down_left system\n", "error field 2 (high): expected true, false or -\n", 1);
}

/// Two integer outputs, one of them below zero (`int[-1..1]`), for the drivers.
const LANE: &str = "\
game lane
input x: int[-5..5]
output dx: int[-1..1]
output boost: int[0..1]
observe x always
init x == 0
environment x' == max(min(x + dx + boost + 1, 5), -5) || x' == max(min(x + dx - 1, 5), -5)
always not x >= 4 || x <= -4
always not boost == 1 && x > 0
";

/// An integer output is an integer in the generated code (C `int64_t`, Rust `i64`,
/// Python `int`), not an enum: the controllers of examples/speed.psg and of a model
/// with a negative range compile, step as psg's, print the letter as the number and
/// refuse a value outside the range or not written as psg writes it.
#[test]
fn generated_code_has_integer_outputs_as_integers() {
    let dir = scratch("integer-outputs-model");
    let lane = dir.join("lane.psg");
    std::fs::write(&lane, LANE).expect("writes the model");
    let lane = lane.display().to_string();
    for language in [Language::C, Language::Rust, Language::Python] {
        agrees("integer-outputs", language, &["examples/speed.psg", &lane]);
    }
    let (game, certificate, _) = solved(&lane);
    let Evidence::Realizable { controller } = &certificate.evidence else { panic!("lane is not realizable") };
    let code = |language| generate(&game, controller, language).expect("generates");
    let c = code(Language::C);
    assert!(c.contains("    int64_t dx;") && c.contains("    int64_t boost;"), "{c}");
    let rust = code(Language::Rust);
    assert!(rust.contains("pub dx: i64,") && rust.contains("pub boost: i64,"), "{rust}");
    let python = code(Language::Python);
    assert!(python.contains("    dx: int\n") && python.contains("    boost: int\n"), "{python}");
    // The drivers print the numbers and read them only as psg writes them.
    let mut programs = drivers("integer-outputs", &lane);
    let (printed, _) = run_with_status(&mut programs[0].1, b"0 -1 0 system\n");
    let first = printed.lines().next().unwrap_or_default().to_string();
    let letter = first.split_once(' ').map(|(_, letter)| letter.to_string()).unwrap_or_default();
    let numbers = letter.strip_prefix('(').and_then(|rest| rest.strip_suffix(')')).unwrap_or_default();
    assert!(numbers.split(',').all(|number| number.parse::<i64>().is_ok()), "{printed}");
    let dx = "error field 2 (dx): expected one of -1, 0, 1";
    all_print(
        &mut programs,
        b"0 -1 0 system\n0 2 0 system\n0 +1 0 system\n0 01 0 system\n",
        &format!("{first}\n{dx}\n{dx}\n{dx}\n"),
        1,
    );
}
