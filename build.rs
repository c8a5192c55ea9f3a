fn main() {
    lalrpop::Configuration::new()
        .set_in_dir("grammar")
        .emit_rerun_directives(true)
        .process()
        .expect("the grammar in grammar/ must generate a parser");
    z3_rpath();
}

/// Records the directory of the Z3 that scripts/setup.sh installs (`.z3/z3/lib`, set in
/// .cargo/config.toml) as an rpath of psg's binaries and tests, so they find that libz3
/// without LD_LIBRARY_PATH. It is recorded whether or not the directory exists: with a
/// system Z3 the loader skips it, and checking here would make the build script rerun on
/// every build.
fn z3_rpath() {
    println!("cargo:rerun-if-env-changed=PSG_Z3_LIBRARY_DIR");
    let Ok(dir) = std::env::var("PSG_Z3_LIBRARY_DIR") else {
        return;
    };
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    if os == "linux" || os == "macos" || os.ends_with("bsd") {
        println!("cargo:rustc-link-arg=-Wl,-rpath,{dir}");
    }
}
