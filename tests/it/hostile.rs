//! Hostile input and faults (issue 13): deep nesting and long chains, huge constants,
//! definition blow-up, closed and full output streams, bad numeric flags, outputs that
//! would overwrite an input. Nothing may crash, hang or lose a file.

use std::path::PathBuf;

use super::{psg, text};

/// A model whose specification is `spec`, written to a fresh file.
fn model_with_spec(name: &str, spec: &str) -> PathBuf {
    write_model(
        name,
        &format!(
            "game g\nenum M {{ a, b }}\ninput x: int\noutput u: M\nobserve x always\ninit x == 0 && u == a\n\
             environment {{\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}}\nalways not {spec}\n"
        ),
    )
}

fn write_model(name: &str, source: &str) -> PathBuf {
    super::write_temp_model("hostile", name, source)
}

fn run(args: &[&str], path: &std::path::Path) -> std::process::Output {
    let mut all: Vec<&str> = args.to_vec();
    let path = path.to_string_lossy().into_owned();
    all.push(&path);
    psg(&all)
}

/// The program ended by itself with one of `codes`: no panic (101), no abort (134),
/// no stack overflow (a signal).
fn assert_ended(output: &std::process::Output, codes: &[i32], what: &str) {
    let stderr = text(&output.stderr);
    assert!(
        output.status.code().is_some_and(|code| codes.contains(&code)),
        "{what}: status {:?}\n{}",
        output.status,
        stderr.chars().take(2000).collect::<String>()
    );
    assert!(!stderr.contains("panicked") && !stderr.contains("overflow"), "{what}: {stderr}");
}

#[test]
fn a_chain_of_100000_conjuncts_is_checked_printed_and_formatted() {
    let spec = (0..100_000).map(|k| format!("x >= {k}")).collect::<Vec<_>>().join(" && ");
    let path = model_with_spec("chain.psg", &spec);
    for command in ["check", "ir", "fmt"] {
        let output = run(&[command], &path);
        assert_ended(&output, &[0], command);
    }
    let formatted = text(&run(&["fmt"], &path).stdout);
    assert!(formatted.contains("&& x >= 99999"), "the whole chain is printed");
    let ir = text(&run(&["ir"], &path).stdout);
    assert!(ir.contains("x >= 99999"), "the whole chain is lowered");
}

#[test]
fn long_disjunctions_and_sums_work() {
    let spec = (0..100_000).map(|k| format!("x >= {}", k + 5)).collect::<Vec<_>>().join(" || ");
    let path = model_with_spec("or_chain.psg", &spec);
    assert_ended(&run(&["check"], &path), &[0], "|| chain");
    let sum = (0..100_000).map(|k| if k % 2 == 0 { "1" } else { "x" }).collect::<Vec<_>>().join(" + ");
    let path = model_with_spec("sum.psg", &format!("{sum} - x - 2 >= 3"));
    assert_ended(&run(&["check"], &path), &[0], "+ chain");
    let ir = text(&run(&["ir"], &path).stdout);
    // The whole sum is one flat term, printed to its end.
    assert!(ir.trim_end().ends_with("1 + x - x - 2 >= 3"), "{}", ir.chars().rev().take(200).collect::<String>());
}

#[test]
fn a_long_chain_is_solved() {
    // A chain the size a generated model reaches, through the whole engine.
    let spec = (0..20_000).map(|_| "x >= 5").collect::<Vec<_>>().join(" && ");
    let path = model_with_spec("solve_chain.psg", &spec);
    let output = run(&["solve", "--timeout", "120"], &path);
    assert_ended(&output, &[0], "solve");
    assert!(text(&output.stdout).contains("realizable"), "{}", text(&output.stdout));
}

#[test]
fn deep_nesting_is_refused_with_a_diagnostic_not_a_crash() {
    let nots = model_with_spec("nots.psg", &format!("{}x >= 0", "!".repeat(100_000)));
    let parens = model_with_spec("parens.psg", &format!("{}x >= 0{}", "(".repeat(100_000), ")".repeat(100_000)));
    for path in [&nots, &parens] {
        for command in ["check", "ir", "fmt", "solve"] {
            let output = run(&[command], path);
            assert_ended(&output, &[1], command);
            assert!(text(&output.stderr).contains("[E0006]"), "{command}: {}", text(&output.stderr));
        }
    }
    // Just inside the limit everything still works.
    let inside = model_with_spec("inside.psg", &format!("{}x >= 4{}", "(".repeat(250), ")".repeat(250)));
    for command in ["check", "ir", "fmt"] {
        assert_ended(&run(&[command], &inside), &[0], command);
    }
    assert_ended(&run(&["solve"], &inside), &[0], "solve");
}

#[test]
fn deep_nesting_in_the_repl_is_a_diagnostic() {
    let formula = format!("{}x >= 0{}", "(".repeat(100_000), ")".repeat(100_000));
    let error = psg::syntax::parse_expr(&formula).err().unwrap_or_default();
    assert_eq!(error.first().map(|d| d.code), Some("E0006"));
}

#[test]
fn resource_limits_are_diagnosed_quickly() {
    // Before the limits these never returned (squaring), or ran out of memory
    // (doubling definitions); now each is one coded diagnostic, fast even unoptimised.
    for (file, code) in [
        ("tests/ui/E0132_definition_expansion_too_large.psg", "E0132"),
        ("tests/ui/E0133_definitions_nested_too_deep.psg", "E0133"),
        ("tests/ui/E0134_constant_too_large.psg", "E0134"),
        ("tests/ui/E0135_enum_too_large.psg", "E0135"),
        ("tests/ui/E0136_alphabet_too_large.psg", "E0136"),
    ] {
        let started = std::time::Instant::now();
        let output = psg(&["check", file]);
        assert_ended(&output, &[1], file);
        assert!(text(&output.stderr).contains(&format!("[{code}]")), "{file}: {}", text(&output.stderr));
        assert!(started.elapsed().as_secs() < 10, "{file} took {:?}", started.elapsed());
    }
    // A long literal is refused before it is parsed into a number.
    let path = model_with_spec("literal.psg", &format!("x >= {}", "9".repeat(200_000)));
    let output = run(&["check"], &path);
    assert_ended(&output, &[1], "literal");
    assert!(text(&output.stderr).contains("[E0134]"));
}

/// Runs psg with stdout sent to `stdout` and stdin from `stdin`.
fn psg_with(args: &[&str], stdout: std::process::Stdio, stdin: Option<&[u8]>) -> std::process::Output {
    use std::io::Write;
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(args)
        .current_dir(super::root())
        .env("NO_COLOR", "1")
        .stdin(if stdin.is_some() { std::process::Stdio::piped() } else { std::process::Stdio::null() })
        .stdout(stdout)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|error| panic!("cannot run psg: {error}"));
    if let (Some(bytes), Some(mut pipe)) = (stdin, child.stdin.take()) {
        pipe.write_all(bytes).unwrap_or_else(|error| panic!("{error}"));
    }
    child.wait_with_output().unwrap_or_else(|error| panic!("{error}"))
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_an_error_message_and_status_2() {
    for args in [
        &["check", "examples/paper/example2.psg"][..],
        &["solve", "examples/paper/example2.psg"],
        &["ir", "examples/paper/example2.psg"],
    ] {
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap_or_else(|error| panic!("{error}"));
        let output = psg_with(args, full.into(), None);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {}", text(&output.stderr));
        let stderr = text(&output.stderr);
        assert!(stderr.contains("cannot write to standard output"), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

#[cfg(unix)]
#[test]
fn a_closed_stdout_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    // The reader goes away before psg writes: the write gets SIGPIPE (or EPIPE).
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(["solve", "examples/paper/example2.psg"])
        .current_dir(super::root())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|error| panic!("cannot run psg: {error}"));
    drop(child.stdout.take());
    let output = child.wait_with_output().unwrap_or_else(|error| panic!("{error}"));
    let quiet = output.status.signal() == Some(libc::SIGPIPE) || output.status.code() == Some(141);
    assert!(quiet, "status {:?}: {}", output.status, text(&output.stderr));
    assert!(output.stderr.is_empty(), "{}", text(&output.stderr));
}

#[test]
fn bad_time_limits_are_refused_with_a_message() {
    for (flag, command) in
        [("--timeout", "solve"), ("--timeout", "sensors"), ("--budget", "sensors"), ("--timeout", "simulate")]
    {
        for value in ["1e19", "NaN", "-1", "inf", "soon"] {
            let argument = format!("{flag}={value}");
            let output = psg(&[command, &argument, "examples/paper/example2.psg"]);
            assert_eq!(output.status.code(), Some(2), "{command} {argument}: {}", text(&output.stderr));
            let stderr = text(&output.stderr);
            assert!(stderr.contains("seconds") && !stderr.contains("panicked"), "{command} {argument}: {stderr}");
        }
    }
}

#[test]
fn an_output_that_is_the_input_is_refused() {
    let path = write_model("same.psg", super::BLIND);
    let dir = path.parent().unwrap_or(&path).to_path_buf();
    let spelled_otherwise = dir.join(".").join("same.psg");
    let spelled = spelled_otherwise.to_string_lossy().into_owned();
    let output = run(&["solve", "--strategy", &spelled], &path);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output.stderr));
    assert!(text(&output.stderr).contains("is the input file"), "{}", text(&output.stderr));
    let output = run(&["sensors", "--emit-model", &spelled], &path);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output.stderr));
    assert_eq!(std::fs::read_to_string(&path).unwrap_or_default(), super::BLIND, "the model is intact");
}

#[test]
fn fmt_write_replaces_the_file_whole_and_leaves_no_temporary() {
    let path = write_model("fmt_write.psg", &super::BLIND.replace("init x == 4", "init   x==4"));
    let output = run(&["fmt", "--write"], &path);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    assert!(std::fs::read_to_string(&path).unwrap_or_default().contains("init x == 4"));
    let dir = path.parent().unwrap_or(&path);
    let leftovers: Vec<String> = std::fs::read_dir(dir)
        .map(|entries| entries.flatten().map(|entry| entry.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    assert!(leftovers.iter().all(|name| !name.contains("psg-tmp")), "{leftovers:?}");
}

#[test]
fn a_byte_order_mark_crlf_and_tabs_are_accepted() {
    let source = format!("\u{feff}{}", super::BLIND.replace('\n', "\r\n").replace("  ", "\t"));
    let path = write_model("bom.psg", &source);
    let output = run(&["check"], &path);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let formatted = run(&["fmt"], &path);
    assert_eq!(formatted.status.code(), Some(0));
    assert!(!text(&formatted.stdout).starts_with('\u{feff}'), "fmt drops the mark");
    // A diagnostic's position still counts from the file's first byte.
    let broken = write_model("bom_bad.psg", "\u{feff}game g\ninput x: rea\n");
    let stderr = text(&run(&["check"], &broken).stderr);
    assert!(stderr.contains("bom_bad.psg:2:10"), "{stderr}");
}

#[test]
fn a_repl_script_line_that_is_not_utf8_is_an_error_naming_the_line() {
    let script: &[u8] = b":predicates\n\xff\xfe :help\n:quit\n";
    let output = psg_with(&["repl", "examples/paper/example2.psg"], std::process::Stdio::piped(), Some(script));
    assert_eq!(output.status.code(), Some(1), "{}", text(&output.stderr));
    assert!(text(&output.stderr).contains("line 2 of the script is not valid UTF-8"), "{}", text(&output.stderr));
}

#[cfg(target_os = "linux")]
#[test]
fn the_memory_cap_ends_a_run_as_inconclusive() {
    let output = psg(&["solve", "--max-memory", "1", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(20), "{}", text(&output.stderr));
    assert!(
        text(&output.stdout).contains("inconclusive: the memory limit (1 MB) was reached"),
        "{}",
        text(&output.stdout)
    );
    let output = psg(&["solve", "--max-memory", "0", "examples/paper/example2.psg"]);
    assert_eq!(output.status.code(), Some(2), "a cap of 0 MB is a usage error");
}

#[test]
fn an_input_that_no_formula_reads_gets_no_predicates() {
    // `w` is observed and kept by the frame rule, and read nowhere else: before,
    // refinement added `w == n0` ... `w == n7` and the game grew from 8 to 64 sets.
    let path = write_model(
        "unread.psg",
        "game g\nenum M { a, b }\nenum Noise { n0, n1, n2, n3, n4, n5, n6, n7 }\ninput x: int\ninput w: Noise\n\
         output u: M\nobserve x always\nobserve w always\ninit x == 0 && u == a\n\
         environment {\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}\nalways not x >= 3 || x <= -3\n",
    );
    // A property of the abstraction: the symbolic engine, which `auto` picks for this
    // fully observed model, has no predicates.
    let output = run(&["solve", "--json", "--engine", "cegar"], &path);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let document: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap_or_default();
    let predicates = document["predicates"].as_array().cloned().unwrap_or_default();
    assert!(predicates.iter().all(|p| !p.as_str().unwrap_or("").contains('w')), "{predicates:?}");
    assert_eq!(document["abstract_states"], 8);
}

#[test]
fn solve_prints_one_counterexample_trace_with_its_reason_and_counts_the_rest() {
    let output = psg(&["solve", "examples/sensors/local.psg"]);
    assert_eq!(output.status.code(), Some(10), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    assert_eq!(stdout.matches("  trace ").count(), 1, "{stdout}");
    assert!(stdout.contains("the system loses: node"), "{stdout}");
    assert!(stdout.contains("more traces (--all-traces prints them"), "{stdout}");
    let all = text(&psg(&["solve", "--all-traces", "examples/sensors/local.psg"]).stdout);
    let traces = all.matches("  trace ").count();
    assert!(traces > 1 && all.matches("the system loses").count() == traces, "{all}");
    let json = psg(&["solve", "--json", "examples/sensors/local.psg"]);
    let document: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap_or_default();
    assert_eq!(document["witness"]["traces"].as_array().map(Vec::len), Some(traces), "JSON keeps every trace");
}

/// The library's promise: input within the nesting limit is checked, formatted,
/// printed and solved in a thread with std's default 2 MiB stack, unoptimised. (The
/// `psg` program gives its threads more, for definitions nested up to their limit.)
#[test]
fn the_nesting_limit_fits_a_default_thread_stack() {
    let chain = (0..5000).map(|k| format!("x >= {}", k % 7)).collect::<Vec<_>>().join(" && ");
    let shapes = [
        format!("{}{chain}{}", "!(".repeat(127), ")".repeat(127)),
        (0..250).map(|k| format!("x >= {k}")).collect::<Vec<_>>().join(" => "),
        (0..250).map(|k| format!("x >= {k}")).collect::<Vec<_>>().join(" <=> "),
        format!(
            "{}x >= 0{}",
            (0..120).map(|k| format!("(if x >= {k} then ")).collect::<String>(),
            " else x <= 2)".repeat(120)
        ),
        format!("{}x{} >= 3", "-(".repeat(120), ")".repeat(120)),
    ];
    for spec in shapes {
        let source = format!(
            "game g\nenum M {{ a, b }}\ninput x: int\noutput u: M\nobserve x always\ninit x == 0 && u == a\n\
             environment {{\n  when u == a: x' == x + 1\n  when u == b: x' == x - 1\n}}\nalways not {spec}\n"
        );
        let worker = std::thread::Builder::new().stack_size(2 << 20).spawn(move || {
            let (_, checked) = psg::check::check_source(&source);
            let game = checked.game.unwrap_or_else(|| panic!("{:?}", checked.diagnostics.first()));
            let _ = psg::ir::print_game(&game);
            let _ = psg::syntax::format::format_source(&source);
            let limits = psg::engine::Limits {
                max_iterations: 3,
                timeout: Some(std::time::Duration::from_secs(30)),
                max_states: 2000,
            };
            psg::engine::Engine::new(game, limits).run().name().to_string()
        });
        let verdict = worker.and_then(|thread| thread.join().map_err(|_| std::io::Error::other("panicked")));
        assert!(verdict.is_ok(), "{verdict:?}");
    }
}

#[test]
fn definitions_nested_to_their_limit_solve_in_the_program() {
    let mut source = String::from(
        "game g\nenum M { a, b }\ninput x: real\noutput u: M\nobserve x always\ninit x == 0 && u == a\n\
         environment { when u == a: x' == x + 1\n  when u == b: x' == x - 1 }\ndefine d0 = x >= 1\n",
    );
    for k in 1..250 {
        source.push_str(&format!("define d{k} = !(d{} => x >= {k})\n", k - 1));
    }
    source.push_str("always not d249\n");
    let path = write_model("deep_definitions.psg", &source);
    let output = run(&["solve", "--max-iterations", "1", "--timeout", "60"], &path);
    assert_ended(&output, &[0, 10, 20], "solve");
}

#[test]
fn a_concrete_dead_end_is_warned_about_with_an_example_state() {
    // Before, both were "realizable" with no warning: the abstract game has no set
    // without a move, but concrete states with none.
    let guard = write_model(
        "dead_guard.psg",
        "game dead\nenum A { go, stop }\ninput x: int\noutput a: A\nobserve x always\ninit x == 0 && a == go\n\
         environment {\n  when a == go && x < 3: x' == x + 1\n  when a == stop: x' == x\n}\nalways not x >= 10\n",
    );
    let range = write_model(
        "dead_range.psg",
        "game range\nenum A { go }\ninput x: int[0..3]\noutput a: A\nobserve x always\ninit x == 0\n\
         environment {\n  when a == go: x' == x + 1\n}\nalways not x <= -1\n",
    );
    // Both engines warn: the abstraction of a reachable knowledge set, the symbolic
    // engine of a state its controller reaches.
    for (engine, place) in
        [("cegar", "some states of a reachable knowledge set"), ("symbolic", "some states the controller reaches")]
    {
        for (path, example) in [(&guard, "a = go"), (&range, "x = 3")] {
            let output = run(&["solve", "--engine", engine], path);
            assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
            let stderr = text(&output.stderr);
            assert!(stderr.contains(&format!("the environment has no move from {place}, e.g.")), "{engine}: {stderr}");
            assert!(stderr.contains(example), "{engine}: {stderr}");
        }
    }
    // A model whose environment can always move gets no such warning.
    let output = psg(&["solve", "examples/paper/example2.psg"]);
    assert!(!text(&output.stderr).contains("no move from some states"), "{}", text(&output.stderr));
}

/// A fresh directory for output targets that are not regular files.
#[cfg(unix)]
fn special_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("psg-special-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|error| panic!("{error}"));
    dir
}

/// Every command-line flag that writes a file, with the file `out`: each run on
/// example 2 (realizable), so that each writes.
#[cfg(unix)]
fn writers(out: &str) -> Vec<Vec<String>> {
    let model = "examples/paper/example2.psg";
    [
        vec!["solve", "--certificate", out, model],
        vec!["solve", "--strategy", out, model],
        vec!["solve", "--emit-controller", "c", out, model],
        vec!["simulate", "--steps", "4", "--svg", out, model],
        vec!["sensors", "--emit-model", out, model],
    ]
    .into_iter()
    .map(|args| args.into_iter().map(str::to_string).collect())
    .collect()
}

#[cfg(target_os = "linux")]
fn is_character_device(path: &std::path::Path, device: (u32, u32)) -> bool {
    use std::os::unix::fs::{FileTypeExt, MetadataExt};
    std::fs::symlink_metadata(path).is_ok_and(|metadata| {
        let rdev = metadata.rdev();
        metadata.file_type().is_char_device() && (libc::major(rdev), libc::minor(rdev)) == device
    })
}

/// Issue 25, item 10: an output that is a device is written to, never replaced (as
/// root, the old rename replaced `/dev/null` itself). The devices are made here, in a
/// scratch directory, never the system's.
#[cfg(target_os = "linux")]
#[test]
fn outputs_onto_devices_write_to_them_and_leave_the_node() {
    // SAFETY: geteuid has no preconditions.
    if unsafe { libc::geteuid() } != 0 {
        eprintln!("skipped: making device nodes needs root");
        return;
    }
    let dir = special_dir("devices");
    let null = dir.join("null");
    let full = dir.join("full");
    for (path, minor) in [(&null, 3), (&full, 7)] {
        let name = std::ffi::CString::new(path.to_string_lossy().into_owned()).unwrap_or_default();
        // SAFETY: a valid C string; mknod only creates the node.
        let made = unsafe { libc::mknod(name.as_ptr(), libc::S_IFCHR | 0o666, libc::makedev(1, minor)) };
        assert_eq!(made, 0, "mknod {}: {}", path.display(), std::io::Error::last_os_error());
    }
    for args in writers(&null.to_string_lossy()) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = psg(&args);
        assert_eq!(output.status.code(), Some(0), "{args:?}: {}", text(&output.stderr));
        assert!(is_character_device(&null, (1, 3)), "{args:?} replaced the null device");
    }
    for args in writers(&full.to_string_lossy()) {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = psg(&args);
        let stderr = text(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains("error[psg::unwritable-output]: cannot write"), "{args:?}: {stderr}");
        assert!(is_character_device(&full, (1, 7)), "{args:?} replaced the full device");
    }
    let leftovers: Vec<String> = std::fs::read_dir(&dir)
        .map(|entries| entries.flatten().map(|entry| entry.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    assert_eq!(leftovers.len(), 2, "no temporary file is left: {leftovers:?}");
}

/// Issue 25, item 10: an output that is a FIFO stays one, and its reader gets the
/// whole file (the old rename left a regular file where the FIFO was).
#[cfg(unix)]
#[test]
fn outputs_onto_a_fifo_reach_its_reader() {
    use std::os::unix::fs::FileTypeExt;
    let dir = special_dir("fifo");
    let fifo = dir.join("fifo");
    let name = std::ffi::CString::new(fifo.to_string_lossy().into_owned()).unwrap_or_default();
    // SAFETY: a valid C string; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o600) }, 0, "{}", std::io::Error::last_os_error());
    for args in writers(&fifo.to_string_lossy()) {
        let (sender, received) = std::sync::mpsc::channel();
        let reader_path = fifo.clone();
        // Opening a FIFO to read waits for a writer; a psg that never opens it leaves
        // this thread waiting, and the test fails on the file type below instead.
        std::thread::spawn(move || {
            let _ = sender.send(std::fs::read_to_string(&reader_path).unwrap_or_default());
        });
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let output = psg(&args);
        assert_eq!(output.status.code(), Some(0), "{args:?}: {}", text(&output.stderr));
        let still_fifo = std::fs::symlink_metadata(&fifo).is_ok_and(|m| m.file_type().is_fifo());
        assert!(still_fifo, "{args:?} replaced the FIFO");
        let content = received.recv_timeout(std::time::Duration::from_secs(60)).unwrap_or_default();
        let complete = match args[0] {
            "simulate" => content.trim_end().ends_with("</svg>"),
            "sensors" => content.contains("observe x"),
            _ if args[1] == "--emit-controller" => content.contains("psg_step"),
            _ => content.starts_with('{') && content.trim_end().ends_with('}'),
        };
        assert!(complete, "{args:?}: the reader got {content:?}");
    }
}

/// Runs psg in `dir` with stdout a pipe whose reader is gone before psg writes.
#[cfg(unix)]
fn with_stdout_closed(args: &[&str], dir: &std::path::Path) -> std::process::Output {
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
        .args(args)
        .current_dir(dir)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap_or_else(|error| panic!("cannot run psg: {error}"));
    drop(child.stdout.take());
    child.wait_with_output().unwrap_or_else(|error| panic!("{error}"))
}

/// Issue 25, item 13: the files asked for are written whatever happens to stdout
/// (`psg solve … | true` exited 141 and wrote neither): a closed pipe, and a full
/// disk, still give the files a run with a reader gives, byte for byte.
#[cfg(target_os = "linux")]
#[test]
fn requested_files_are_written_when_stdout_is_closed_or_full() {
    use std::os::unix::process::ExitStatusExt;
    let model = super::root().join("examples/paper/example2.psg");
    let model = model.to_string_lossy().into_owned();
    let runs: [(&[&str], &[&str]); 4] = [
        (&["solve", "--certificate", "c.json", "--emit-controller", "c", "c.c"], &["c.json", "c.c"]),
        (&["solve", "--verbose", "--strategy", "s.json", "--certificate", "c.json"], &["s.json", "c.json"]),
        (&["sensors", "--emit-model", "m.psg"], &["m.psg"]),
        (&["simulate", "--steps", "6", "--svg", "run.svg"], &["run.svg"]),
    ];
    for (index, (flags, files)) in runs.iter().enumerate() {
        let mut args = flags.to_vec();
        args.push(&model);
        let expected_dir = special_dir(&format!("stdout-read-{index}"));
        let read = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
            .args(&args)
            .current_dir(&expected_dir)
            .output()
            .unwrap_or_else(|error| panic!("{error}"));
        assert_eq!(read.status.code(), Some(0), "{args:?}: {}", text(&read.stderr));
        let closed_dir = special_dir(&format!("stdout-closed-{index}"));
        let closed = with_stdout_closed(&args, &closed_dir);
        let quiet = closed.status.signal() == Some(libc::SIGPIPE) || closed.status.code() == Some(141);
        assert!(quiet, "{args:?}: status {:?}: {}", closed.status, text(&closed.stderr));
        let full_dir = special_dir(&format!("stdout-full-{index}"));
        let full = std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap_or_else(|error| panic!("{error}"));
        let on_full = std::process::Command::new(env!("CARGO_BIN_EXE_psg"))
            .args(&args)
            .current_dir(&full_dir)
            .stdout(full)
            .output()
            .unwrap_or_else(|error| panic!("{error}"));
        assert_eq!(on_full.status.code(), Some(2), "{args:?}: {}", text(&on_full.stderr));
        assert!(text(&on_full.stderr).contains("cannot write to standard output"), "{}", text(&on_full.stderr));
        for file in *files {
            let expected = std::fs::read(expected_dir.join(file)).unwrap_or_else(|error| panic!("{file}: {error}"));
            for dir in [&closed_dir, &full_dir] {
                let written = std::fs::read(dir.join(file)).unwrap_or_default();
                assert!(written == expected, "{args:?}: {file} in {} is missing or incomplete", dir.display());
            }
        }
    }
}

/// An input larger than psg reads (a sparse file, so the test writes nothing much) is
/// refused with the unreadable-input failure before it is read: it was read whole.
#[test]
fn an_input_larger_than_the_read_bound_is_refused() {
    let path = write_model("huge.psg", "game g\n");
    let file = std::fs::OpenOptions::new().write(true).open(&path).unwrap_or_else(|error| panic!("{error}"));
    file.set_len(psg::input::MAX_INPUT_BYTES + 1).unwrap_or_else(|error| panic!("{error}"));
    drop(file);
    for command in ["check", "fmt", "solve"] {
        let output = run(&[command], &path);
        assert_eq!(output.status.code(), Some(2), "{command}: {}", text(&output.stderr));
        let stderr = text(&output.stderr);
        assert!(
            stderr.contains("error[psg::unreadable-input]") && stderr.contains("larger than 64 MiB"),
            "{command}: {stderr}"
        );
    }
    let _ = std::fs::remove_file(&path);
}

/// A device with no end (read only; nothing is written to it) is refused the same way.
#[cfg(target_os = "linux")]
#[test]
fn reading_dev_zero_stops_at_the_read_bound() {
    let output = psg(&["check", "/dev/zero"]);
    assert_eq!(output.status.code(), Some(2), "{}", text(&output.stderr));
    assert!(text(&output.stderr).contains("larger than 64 MiB"), "{}", text(&output.stderr));
}
