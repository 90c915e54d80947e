//! The layering holds: the domain library stays pure (no HTTP or async
//! crates, no I/O, no clocks, no environment, no global state); the
//! operations and the CLI know no HTTP or async crate; the CLI and the
//! HTTP layer do not know each other; the configuration knows neither; and
//! no source file grows past 800 lines of non-test code. Checked on the
//! source text so a stray `use` fails the build's tests, not a review.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("the source folder is readable") {
        let path = entry.expect("directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Code outside `#[cfg(test)]` modules: tests may print and read files.
fn non_test_code(text: &str) -> &str {
    match text.find("#[cfg(test)]") {
        Some(at) => &text[..at],
        None => text,
    }
}

#[test]
fn the_domain_never_touches_http_async_io_clocks_or_globals() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/domain");
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    assert!(files.len() > 10, "found only {} domain files", files.len());
    let forbidden = [
        "axum",
        "tokio",
        "utoipa",
        "tower",
        "hyper",
        "std::fs",
        "std::net",
        "std::env",
        "std::io::stdin",
        "SystemTime",
        "Instant::now",
        "thread_local!",
        "static mut",
        "OnceLock",
        "println!",
    ];
    let mut offences = Vec::new();
    for file in &files {
        let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name == "tests.rs" {
            continue;
        }
        let text = std::fs::read_to_string(file).expect("readable source");
        for (n, line) in non_test_code(&text).lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for word in forbidden {
                if code.contains(word) {
                    offences.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        offences.is_empty(),
        "impure domain code:\n{}",
        offences.join("\n")
    );
}

fn src(part: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src").join(part)
}

/// Lines of non-test code under `dirs` (files or folders) that mention one
/// of `words` outside a comment, as `file:line: text`.
fn mentions(dirs: &[&str], words: &[&str]) -> Vec<String> {
    let mut files = Vec::new();
    for dir in dirs {
        let path = src(dir);
        if path.is_dir() {
            rust_files(&path, &mut files);
        } else {
            files.push(path);
        }
    }
    assert!(!files.is_empty(), "no sources under {dirs:?}");
    let mut offences = Vec::new();
    for file in &files {
        let text = std::fs::read_to_string(file).expect("readable source");
        for (n, line) in non_test_code(&text).lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            if words.iter().any(|w| code.contains(w)) {
                offences.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
            }
        }
    }
    offences
}

#[test]
fn the_operations_and_the_cli_know_no_http_or_async_crate() {
    let offences = mentions(&["ops", "cli"], &["axum", "tower", "hyper", "tokio"]);
    assert!(
        offences.is_empty(),
        "HTTP or async code in ops or cli:\n{}",
        offences.join("\n")
    );
}

#[test]
fn the_cli_and_the_http_layer_do_not_import_each_other() {
    let cli = mentions(&["cli"], &["crate::api", "motionsmith::api"]);
    assert!(cli.is_empty(), "cli imports api:\n{}", cli.join("\n"));
    let api = mentions(&["api"], &["crate::cli", "motionsmith::cli"]);
    assert!(api.is_empty(), "api imports cli:\n{}", api.join("\n"));
}

#[test]
fn the_configuration_knows_neither_front_end() {
    let offences = mentions(
        &["config.rs"],
        &["crate::cli", "crate::api", "cli::", "api::"],
    );
    assert!(
        offences.is_empty(),
        "config.rs imports a front end:\n{}",
        offences.join("\n")
    );
}

#[test]
fn no_source_file_is_longer_than_800_lines_of_non_test_code() {
    let mut files = Vec::new();
    rust_files(&src(""), &mut files);
    let long: Vec<String> = files
        .iter()
        .filter(|f| f.file_name().is_none_or(|n| n != "tests.rs"))
        .filter_map(|file| {
            let text = std::fs::read_to_string(file).expect("readable source");
            let lines = non_test_code(&text).lines().count();
            (lines > 800).then(|| format!("{}: {lines} lines", file.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over 800 lines:\n{}",
        long.join("\n")
    );
}
