//! The C++ clients of `tests/cpp/` and the examples of `examples/` (added by
//! `tests/cpp/CMakeLists.txt`), built with CMake as an outside project builds them: the
//! source-tree package (`-DFoliated_DIR=<repo>/cmake`), the same under AddressSanitizer and
//! LeakSanitizer (and the C misuse program `capi_misuse.c` under UndefinedBehaviorSanitizer too),
//! the installed package (`cmake -DPREFIX=... -P cmake/install.cmake`), and OMPL's benchmark
//! database holding both `foliated bench`'s and `atlas_guided`'s experiments, and the examples'
//! benchmark. Also the symbols of `libfoliated.so` (dynamic) and of the package's `libfoliated.a`
//! (global): the C ABI and nothing else.
//!
//! They link `target/release/libfoliated.{so,a}`, which `cargo test` does not build: run
//! `cargo build --release --lib` first (`./run test` does). Work directories live under
//! `target/cpp-client/`, one per configuration, recreated by each run. CMake builds with 2 jobs,
//! or with `CMAKE_BUILD_PARALLEL_LEVEL` jobs when that is set.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh (emptied) directory `target/cpp-client/<name>`.
fn fresh(name: &str) -> PathBuf {
    let dir = repo().join("target/cpp-client").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir)
        .unwrap_or_else(|e| panic!("cannot create {}: {e}", dir.display()));
    dir
}

/// Panics with the command to run when the libraries the CMake package points at are missing.
fn require_libraries() {
    for lib in ["libfoliated.a", "libfoliated.so"] {
        let path = repo().join("target/release").join(lib);
        assert!(
            path.exists(),
            "{} is missing: run `cargo build --release --lib` first (`./run test` does it before \
             `cargo test`)",
            path.display()
        );
    }
}

/// What a successful command printed.
struct Ran {
    stdout: String,
    /// The command line, its stdout and its stderr, for messages.
    log: String,
}

/// Runs `cmd`; `Err` (with the command line and its output) when it cannot start or fails.
fn run(cmd: &mut Command) -> Result<Ran, String> {
    let out = cmd
        .output()
        .map_err(|e| format!("cannot start {cmd:?}: {e}"))?;
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let log = format!(
        "$ {cmd:?}\n--- stdout\n{stdout}--- stderr\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    if out.status.success() {
        Ok(Ran { stdout, log })
    } else {
        Err(format!("failed with {}\n{log}", out.status))
    }
}

/// Like [`run`], panicking with the output on failure.
fn check(cmd: &mut Command) -> Ran {
    run(cmd).unwrap_or_else(|e| panic!("{e}"))
}

/// `cmake --build` options: 2 jobs, unless `CMAKE_BUILD_PARALLEL_LEVEL` (which cmake reads when no
/// `--parallel` is given) says how many.
fn parallel() -> Vec<&'static str> {
    if std::env::var_os("CMAKE_BUILD_PARALLEL_LEVEL").is_some() {
        Vec::new()
    } else {
        vec!["--parallel", "2"]
    }
}

/// Builds `target` of the configured CMake project in `build`.
fn build_target(build: &Path, target: &str) {
    check(
        Command::new("cmake")
            .arg("--build")
            .arg(build)
            .args(["--target", target])
            .args(parallel()),
    );
}

/// Configures `tests/cpp` into `build` with `options`, then builds every example.
fn configure_and_build(build: &Path, options: &[String]) -> Result<String, String> {
    let configured = run(Command::new("cmake")
        .arg("-S")
        .arg(repo().join("tests/cpp"))
        .arg("-B")
        .arg(build)
        .args(options))?;
    let built = run(Command::new("cmake")
        .arg("--build")
        .arg(build)
        .args(parallel()))?;
    Ok(configured.log + &built.log)
}

fn source_tree_package() -> String {
    format!("-DFoliated_DIR={}", repo().join("cmake").display())
}

/// The source-tree build of `tests/cpp`, shared by the tests that need it (built once per process).
fn normal_build() -> &'static Path {
    static BUILD: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    require_libraries();
    let built = BUILD.get_or_init(|| {
        let dir = fresh("normal");
        configure_and_build(&dir, &[source_tree_package()]).map(|_| dir)
    });
    match built {
        Ok(dir) => dir,
        Err(e) => panic!("building tests/cpp against the source tree failed:\n{e}"),
    }
}

/// Runs the CMake project's tests (ctest) in `build`, with `env` added; returns ctest's output.
fn ctest(build: &Path, env: &[(&str, &str)]) -> String {
    let mut cmd = Command::new("ctest");
    cmd.current_dir(build)
        .args(["--output-on-failure", "--no-tests=error"]);
    for (k, v) in env {
        cmd.env(k, v);
    }
    check(&mut cmd).log
}

/// Runs `sqlite3 db sql`, returning what it printed.
fn sqlite(db: &Path, sql: &str) -> String {
    check(Command::new("sqlite3").arg(db).arg(sql)).stdout
}

/// The numbers after the name in the row of `table` (sqlite3's `name|n|n|...` lines) for OMPL's
/// planner `geometric_<planner>`; panics, showing `table`, when there is no such row.
fn planner_row(table: &str, planner: &str) -> Vec<u64> {
    table
        .lines()
        .find_map(|l| l.strip_prefix(&format!("geometric_{planner}|")))
        .unwrap_or_else(|| panic!("no runs of {planner}:\n{table}"))
        .split('|')
        .map(|v| v.trim().parse().unwrap_or_else(|_| panic!("{table}")))
        .collect()
}

#[test]
fn package_version_is_the_crate_version() {
    let file = repo().join("cmake/FoliatedConfigVersion.cmake");
    let text = std::fs::read_to_string(&file).expect("cmake/FoliatedConfigVersion.cmake exists");
    let expected = format!("set(PACKAGE_VERSION \"{}\")", env!("CARGO_PKG_VERSION"));
    assert!(
        text.contains(&expected),
        "{} must contain `{expected}` (the version in Cargo.toml)",
        file.display()
    );
}

#[test]
fn package_version_compatibility() {
    // find_package(Foliated <requested> [EXACT]) reads PACKAGE_VERSION_COMPATIBLE / _EXACT.
    let dir = fresh("version");
    let script = dir.join("probe.cmake");
    std::fs::write(
        &script,
        "string(REPLACE \".\" \";\" parts \"${PACKAGE_FIND_VERSION}\")\n\
         list(GET parts 0 PACKAGE_FIND_VERSION_MAJOR)\n\
         list(GET parts 1 PACKAGE_FIND_VERSION_MINOR)\n\
         include(\"${VERSION_FILE}\")\n\
         message(\"compatible=${PACKAGE_VERSION_COMPATIBLE} exact=${PACKAGE_VERSION_EXACT}\")\n",
    )
    .unwrap();
    let version_file = repo().join("cmake/FoliatedConfigVersion.cmake");
    let probe = |requested: &str| {
        let out = check(
            Command::new("cmake")
                .arg(format!("-DPACKAGE_FIND_VERSION={requested}"))
                .arg(format!("-DVERSION_FILE={}", version_file.display()))
                .arg("-P")
                .arg(&script),
        );
        out.log
            .lines()
            .find(|l| l.starts_with("compatible="))
            .unwrap_or_default()
            .to_owned()
    };
    let v = env!("CARGO_PKG_VERSION");
    let [major, minor, patch]: [u32; 3] = {
        let parts: Vec<u32> = v.split('.').map(|p| p.parse().unwrap()).collect();
        parts
            .try_into()
            .expect("Cargo.toml's version is MAJOR.MINOR.PATCH")
    };
    assert_eq!(probe(v), "compatible=TRUE exact=TRUE", "{v}");
    let exact = if patch == 0 { "TRUE" } else { "FALSE" };
    assert_eq!(
        probe(&format!("{major}.{minor}")),
        format!("compatible=TRUE exact={exact}"),
    );
    // A newer minor (a breaking one below 1.0) and a newer major are not met.
    assert_eq!(
        probe(&format!("{major}.{}", minor + 1)),
        "compatible=FALSE exact=FALSE"
    );
    assert_eq!(
        probe(&format!("{}.0", major + 1)),
        "compatible=FALSE exact=FALSE"
    );
}

#[test]
fn missing_library_is_named_with_the_command_that_builds_it() {
    // A source-tree layout whose target/release is empty.
    let fake = fresh("missing-library");
    for (from, to) in [
        ("cmake/FoliatedConfig.cmake", "cmake/FoliatedConfig.cmake"),
        (
            "cmake/FoliatedConfigVersion.cmake",
            "cmake/FoliatedConfigVersion.cmake",
        ),
        (
            "include/foliated/GuidedStateSampler.h",
            "include/foliated/GuidedStateSampler.h",
        ),
        ("Cargo.toml", "Cargo.toml"),
    ] {
        let dest = fake.join(to);
        std::fs::create_dir_all(dest.parent().unwrap()).unwrap();
        std::fs::copy(repo().join(from), &dest).unwrap();
    }
    let err = configure_and_build(
        &fake.join("build"),
        &[format!("-DFoliated_DIR={}", fake.join("cmake").display())],
    )
    .expect_err("configuring against a tree without libraries must fail");
    // CMake wraps messages at 80 columns.
    let err = err.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        err.contains("libfoliated.so is missing") && err.contains("cargo build --release --lib"),
        "the error should name the library and the command that builds it:\n{err}"
    );
}

#[test]
fn source_tree_package_builds_and_runs() {
    let build = normal_build();
    let out = ctest(build, &[]);
    assert!(
        out.contains("100% tests passed"),
        "ctest should run and pass every example:\n{out}"
    );
    // ompl_planner's ompl::tools::Benchmark of two FoliatedRepMap variants loads into OMPL's database.
    let db = fresh("ompl-planner-db").join("results.db");
    check(
        Command::new("ompl_benchmark_statistics")
            .arg(build.join("ompl_planner.log"))
            .arg("-d")
            .arg(&db),
    );
    let runs = sqlite(
        &db,
        "SELECT p.name, COUNT(r.id), SUM(r.solved) FROM runs r JOIN plannerConfigs p \
         ON p.id = r.plannerid GROUP BY p.name ORDER BY p.name;",
    );
    for planner in ["geometric_FoliatedRepMap|3|", "geometric_MTG|3|"] {
        assert!(
            runs.lines().any(|l| l.starts_with(planner)),
            "the benchmark database should hold 3 runs of {planner}; planner|runs|solved:\n{runs}"
        );
    }
}

#[test]
fn examples_benchmark_loads_into_the_ompl_database() {
    let build = normal_build();
    // ctest ran examples/planner_benchmark (source_tree_package_builds_and_runs); run it again
    // here so that this test does not depend on another's order.
    let dir = fresh("examples-benchmark");
    let log = dir.join("foliated_benchmark.log");
    let out = check(
        Command::new(build.join("examples/example_planner_benchmark"))
            .args(["--runs", "4", "--time", "5", "--output"])
            .arg(&log),
    );
    let db = dir.join("results.db");
    check(
        Command::new("ompl_benchmark_statistics")
            .arg(&log)
            .arg("-d")
            .arg(&db),
    );
    let runs = sqlite(
        &db,
        "SELECT p.name, COUNT(r.id), SUM(r.solved), SUM(r.correct_segments), MIN(r.guided_samples) \
         FROM runs r JOIN plannerConfigs p ON p.id = r.plannerid GROUP BY p.name ORDER BY p.name;",
    );
    let experiment = sqlite(&db, "SELECT name FROM experiments;");
    assert_eq!(
        experiment.trim(),
        "foliated_two_spheres_planners",
        "{}",
        out.log
    );
    for planner in [
        "FoliatedRepMap",
        "FoliatedRepMapDynamic",
        "FoliatedRepMapAtlas",
        "FoliatedRepMapAtlasDynamic",
        "MTG",
        "ALEF",
    ] {
        // planner|runs|solved|correct|guided
        let [count, solved, correct, guided] = planner_row(&runs, planner)[..] else {
            panic!("{runs}")
        };
        assert_eq!(count, 4, "{planner}: runs\n{runs}");
        assert!(solved >= 3, "{planner}: solved {solved} of 4\n{runs}");
        assert_eq!(
            correct, solved,
            "{planner}: a solved run's segments failed the check\n{runs}"
        );
        assert!(guided > 0, "{planner}: a run without guided draws\n{runs}");
    }
}

#[test]
fn shared_library_exports_only_the_c_abi() {
    require_libraries();
    let so = dynamic_symbols(&repo().join("target/release/libfoliated.so"));
    let c_abi = so.iter().filter(|s| s.starts_with("foliated_")).count();
    // The C ABI is there (build.rs's header check ties each export to include/foliated.h).
    assert!(
        c_abi >= 50,
        "libfoliated.so exports {c_abi} foliated_* symbols: {so:?}"
    );
    // Nothing else: no cxx bridge helper (`cxxbridge1$...`, which build.rs hides), no C++ or
    // Rust symbol. The toolchain needs no exception: glibc's and the unwinder's symbols are
    // imported, not defined here.
    let other: Vec<&String> = so.iter().filter(|s| !s.starts_with("foliated_")).collect();
    assert!(
        other.is_empty(),
        "libfoliated.so exports {} symbols outside the C ABI (foliated_*): {other:?}",
        other.len()
    );
}

/// The dynamic symbols an ELF file defines (`nm -D --defined-only`), one name a line.
fn dynamic_symbols(file: &Path) -> Vec<String> {
    check(Command::new("nm").args(["-D", "--defined-only"]).arg(file))
        .stdout
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2).map(str::to_owned))
        .collect()
}

/// The global symbols an object or archive defines (`readelf --syms`: GLOBAL or WEAK, not UND),
/// one name each. readelf rather than `nm`: the Rust objects carry embedded LLVM bitcode, which
/// `nm` hands to an installed LLVM plugin that aborts on it.
fn global_symbols(file: &Path) -> Vec<String> {
    check(Command::new("readelf").args(["--syms", "--wide"]).arg(file))
        .stdout
        .lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            (f.len() >= 8 && (f[4] == "GLOBAL" || f[4] == "WEAK") && f[6] != "UND")
                .then(|| f[7].to_owned())
        })
        .collect()
}

/// Panics unless `symbols` (of `what`) are the C ABI and nothing else.
fn only_the_c_abi(symbols: &[String], what: &str) {
    let c_abi = symbols
        .iter()
        .filter(|s| s.starts_with("foliated_"))
        .count();
    assert!(c_abi >= 50, "{what} defines {c_abi} foliated_* symbols");
    let other: Vec<&String> = symbols
        .iter()
        .filter(|s| !s.starts_with("foliated_"))
        .collect();
    assert!(
        other.is_empty(),
        "{what} has {} global symbols outside the C ABI (foliated_*), e.g. {:?}",
        other.len(),
        &other[..other.len().min(20)]
    );
}

#[test]
fn static_library_exports_only_the_c_abi() {
    require_libraries();
    // The archive cargo writes: every symbol of the crate, its dependencies and std, the C++ shim's
    // and cxx's helpers among them (what an application linking it could bind to).
    let raw = global_symbols(&repo().join("target/release/libfoliated.a"));
    let foreign = raw.iter().filter(|s| !s.starts_with("foliated_")).count();
    assert!(
        foreign > 1000 && raw.iter().any(|s| s.contains("cxxbridge1$")),
        "cargo's libfoliated.a was expected to hold the crate's internals ({foreign} other globals)"
    );
    // The package's archive (cmake/FoliatedStatic.cmake, as FoliatedConfig.cmake and install.cmake
    // make it): the C ABI alone.
    let dir = fresh("localized");
    let out = dir.join("libfoliated.a");
    check(
        Command::new("cmake")
            .arg(format!(
                "-DIN={}",
                repo().join("target/release/libfoliated.a").display()
            ))
            .arg(format!("-DOUT={}", out.display()))
            .arg("-P")
            .arg(repo().join("cmake/FoliatedStatic.cmake")),
    );
    only_the_c_abi(&global_symbols(&out), "the localized libfoliated.a");
    // The same C ABI as the shared library.
    let mut a: Vec<String> = global_symbols(&out);
    let mut so = dynamic_symbols(&repo().join("target/release/libfoliated.so"));
    a.sort();
    so.sort();
    assert_eq!(
        a, so,
        "libfoliated.a and libfoliated.so export different C ABIs"
    );
}

#[test]
fn static_library_links_without_replacing_libompl_code() {
    require_libraries();
    // The shared library exports the C ABI and no C++ symbol (no template instantiation of ours).
    let so = dynamic_symbols(&repo().join("target/release/libfoliated.so"));
    assert!(so
        .iter()
        .any(|s| s == "foliated_planner_solve_between_with"));
    let cxx: Vec<&String> = so.iter().filter(|s| s.starts_with("_Z")).collect();
    assert!(
        cxx.is_empty(),
        "libfoliated.so exports C++ symbols: {cxx:?}"
    );
    // An application linking libfoliated.a exports none of the archive's Eigen code, and its projection in
    // libompl runs (issue 13: it aborted in JacobiSVD with our instantiations exported).
    let build = fresh("static");
    check(
        Command::new("cmake")
            .arg("-S")
            .arg(repo().join("tests/cpp"))
            .arg("-B")
            .arg(&build)
            .arg(source_tree_package())
            .arg("-DFOLIATED_USE_STATIC=ON"),
    );
    build_target(&build, "static_projection");
    // The package links its localized archive (in the build directory), with no extra link option.
    let link = std::fs::read_to_string(build.join("CMakeFiles/static_projection.dir/link.txt"))
        .unwrap_or_default();
    let localized = build.join("foliated-static/libfoliated.a");
    // CMake writes the archive's path relative to the build directory.
    assert!(
        link.contains("foliated-static/libfoliated.a") && !link.contains("exclude-libs"),
        "FOLIATED_USE_STATIC=ON should link {} and nothing else:\n{link}",
        localized.display()
    );
    only_the_c_abi(
        &global_symbols(&localized),
        "the source-tree package's libfoliated.a",
    );
    let exe = build.join("static_projection");
    // Eigen::internal::throw_std_bad_alloc() (`throw std::bad_alloc()`, no data, no layout) may be
    // emitted by the application's own Eigen code and bound by libompl: harmless, so not counted.
    let eigen: Vec<String> = dynamic_symbols(&exe)
        .into_iter()
        .filter(|s| s.contains("Eigen") && !s.contains("throw_std_bad_alloc"))
        .collect();
    assert!(
        eigen.is_empty(),
        "the statically linked application exports Eigen code: {eigen:?}"
    );
    let out = check(&mut Command::new(&exe)).stdout;
    assert!(out.contains("200 of 200 projections converged"), "{out}");
}

/// The names `foliated_xxx` written directly before `(` in `text`: the header's functions, or the
/// calls of a source file.
fn called_names(text: &str) -> std::collections::BTreeSet<String> {
    let mut names = std::collections::BTreeSet::new();
    for (i, _) in text.match_indices("foliated_") {
        let name: String = text[i..]
            .chars()
            .take_while(|c| c.is_ascii_lowercase() || *c == '_')
            .collect();
        let before = text[..i].chars().next_back();
        if text[i + name.len()..].starts_with('(')
            && !before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
        {
            names.insert(name);
        }
    }
    names
}

#[test]
fn the_c_misuse_program_calls_every_function_of_the_header() {
    let header = std::fs::read_to_string(repo().join("include/foliated.h")).unwrap();
    let program = std::fs::read_to_string(repo().join("tests/cpp/capi_misuse.c")).unwrap();
    let declared = called_names(&header);
    assert!(declared.len() >= 50, "{declared:?}");
    let called = called_names(&program);
    let missing: Vec<&String> = declared.difference(&called).collect();
    assert!(
        missing.is_empty(),
        "tests/cpp/capi_misuse.c does not call {missing:?}"
    );
}

#[test]
fn examples_run_clean_under_address_sanitizer() {
    require_libraries();
    let build = fresh("asan");
    if let Err(e) = configure_and_build(
        &build,
        &[source_tree_package(), "-DFOLIATED_SANITIZE=ON".to_owned()],
    ) {
        panic!("building tests/cpp with FOLIATED_SANITIZE=ON failed:\n{e}");
    }
    let flags = std::fs::read_to_string(build.join("CMakeFiles/atlas_guided.dir/flags.make"))
        .unwrap_or_default();
    assert!(
        flags.contains("-fsanitize=address"),
        "FOLIATED_SANITIZE=ON should compile with -fsanitize=address:\n{flags}"
    );
    // The C misuse program also under UndefinedBehaviorSanitizer (ctest runs it below).
    let c_flags = std::fs::read_to_string(build.join("CMakeFiles/capi_misuse.dir/flags.make"))
        .unwrap_or_default();
    assert!(
        c_flags.contains("-fsanitize=undefined") && c_flags.contains("-fsanitize=address"),
        "capi_misuse should be built with ASan and UBSan:\n{c_flags}"
    );
    // ASan (and LSan, at exit) make the process exit non-zero on any error or leak.
    ctest(&build, &[("ASAN_OPTIONS", "detect_leaks=1")]);
}

#[test]
fn installed_package_builds_and_runs() {
    require_libraries();
    let prefix = fresh("prefix");
    check(
        Command::new("cmake")
            .arg(format!("-DPREFIX={}", prefix.display()))
            .arg("-P")
            .arg(repo().join("cmake/install.cmake")),
    );
    for file in [
        "include/foliated.h",
        "include/foliated/GuidedStateSampler.h",
        "lib/libfoliated.so",
        "lib/libfoliated.a",
        "lib/cmake/Foliated/FoliatedConfig.cmake",
        "lib/cmake/Foliated/FoliatedConfigVersion.cmake",
    ] {
        assert!(
            prefix.join(file).exists(),
            "install.cmake did not write {file}"
        );
    }
    // The static variant here: the source-tree test covers the shared one.
    let build = fresh("installed");
    check(
        Command::new("cmake")
            .arg("-S")
            .arg(repo().join("tests/cpp"))
            .arg("-B")
            .arg(&build)
            .arg(format!("-DCMAKE_PREFIX_PATH={}", prefix.display()))
            .arg("-DFOLIATED_USE_STATIC=ON"),
    );
    let cache = std::fs::read_to_string(build.join("CMakeCache.txt")).unwrap_or_default();
    let found = format!(
        "Foliated_DIR:PATH={}",
        prefix.join("lib/cmake/Foliated").display()
    );
    assert!(
        cache.contains(&found),
        "the package should be found in the prefix ({found})"
    );
    build_target(&build, "atlas_guided");
    let link = std::fs::read_to_string(build.join("CMakeFiles/atlas_guided.dir/link.txt"))
        .unwrap_or_default();
    assert!(
        link.contains(&prefix.join("lib/libfoliated.a").display().to_string()),
        "FOLIATED_USE_STATIC=ON should link the installed libfoliated.a:\n{link}"
    );
    only_the_c_abi(
        &global_symbols(&prefix.join("lib/libfoliated.a")),
        "the installed libfoliated.a",
    );
    check(&mut Command::new(build.join("atlas_guided")));
}

#[test]
fn benchmark_database_holds_both_experiments() {
    let build = normal_build();
    let dir = fresh("benchmark");
    let atlas_log = dir.join("atlas_guided.log");
    check(Command::new(build.join("atlas_guided")).arg(&atlas_log));
    let bench = dir.join("bench");
    check(
        Command::new(env!("CARGO_BIN_EXE_foliated"))
            .args(["bench", "--robot", "fetch", "--tasks", "slide_cup"])
            .args(["--planners", "repmap", "--trials", "1", "--out"])
            .arg(&bench),
    );
    let foliated_log = bench.join("benchmark.log");
    let experiment = |log: &Path| {
        std::fs::read_to_string(log)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", log.display()))
            .lines()
            .find_map(|l| l.strip_prefix("Experiment ").map(str::to_owned))
            .unwrap_or_else(|| panic!("{} names no experiment", log.display()))
    };
    let (foliated_name, atlas_name) = (experiment(&foliated_log), experiment(&atlas_log));
    assert_ne!(foliated_name, atlas_name);

    let db = dir.join("results.db");
    check(
        Command::new("ompl_benchmark_statistics")
            .arg(&foliated_log)
            .arg(&atlas_log)
            .arg("-d")
            .arg(&db),
    );
    let runs = sqlite(
        &db,
        "SELECT e.name, COUNT(r.id) FROM experiments e LEFT JOIN runs r ON r.experimentid = e.id \
         GROUP BY e.id ORDER BY e.id;",
    );
    for name in [&foliated_name, &atlas_name] {
        let count = runs
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{name}|")))
            .and_then(|n| n.trim().parse::<u32>().ok());
        assert!(
            count.is_some_and(|n| n > 0),
            "experiment {name} should be in the database with runs; experiments|runs:\n{runs}"
        );
    }
    // atlas_guided logs how many samples each run drew through the guided sampler.
    let guided = sqlite(
        &db,
        "SELECT p.name, MIN(r.guided_samples), MAX(r.guided_samples) FROM runs r \
         JOIN plannerConfigs p ON p.id = r.plannerid WHERE r.guided_samples IS NOT NULL \
         GROUP BY p.name ORDER BY p.name;",
    );
    let row = |planner: &str| -> (u64, u64) {
        let fields = planner_row(&guided, planner);
        (fields[0], fields[1])
    };
    assert_eq!(
        row("RRTConnect_atlas_sampler"),
        (0, 0),
        "the stock runs must not sample through the guided sampler:\n{guided}"
    );
    assert!(
        row("RRTConnect_guided_sampler").0 > 0,
        "every guided run must draw guided samples:\n{guided}"
    );
}
