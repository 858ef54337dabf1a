//! Every documentation citation in the tree points at a page and a section that exist, and no
//! file carries an absolute path of a development machine.
//!
//! **Citations.** A citation is `docs/<page>.md`, optionally in backticks, optionally followed
//! by `§<N>` (`N` = digits and dots, e.g. `§2.1`; a range `§3.3-3.4` is checked at its first
//! number), where the `§` may sit on the next line after a comment marker (`//!`, `///`,
//! `//`, `#`, `*`). In every `*.rs` and `*.md` file of the repository:
//! 1. `docs/<page>.md` must exist;
//! 2. `§<N>` must be the number of a heading of that page (a line `#... <N> title` or
//!    `#... <N>. title`);
//! 3. no citation of the old, out-of-tree form is left: `spec §N` / `Spec §N` / `spec's §N`
//!    (the word "spec" directly before `§`), any `<page>.md §N` not written as
//!    `docs/<page>.md` (inside `docs/` itself a bare `<page>.md §N` is a relative citation and
//!    is checked like rule 2), and the out-of-tree page names `cosim-architecture.md`,
//!    `damper-anfis-control.md` and `shared/spec/`. Section signs after other words (`the
//!    paper's §3`, `ISO 2631-1 §6.2.1`) cite other documents and are not checked.
//!
//! **Absolute paths.** A machine path is a slash, one of the directory names `work`, `home`,
//! `root`, `tmp` or `Users`, and another slash, at the start of a path, i.e. not preceded by a
//! letter, digit, `_`, `-`, `.`, `~` or a slash (so a URL such as `https://host/home/x`, or
//! `./tmp/x` and `crates/tmp/x`, do not count). It
//! is flagged in the whole text of `*.md` files, in the comments (`//` to end of line, outside
//! string literals) of `*.rs` files, and in comment lines (starting with `#` or `//`) of
//! `*.toml`, `*.json5`, `*.sh`, `*.py`, `*.yml`/`*.yaml` files and of the scripts under `.ci/`.
//! Code that builds a scratch path with `std::env::temp_dir()` or `tempfile` has no such
//! literal and is not affected; string literals in code are left to review.
//!
//! Skipped: `.git`, every `target` directory, `runs`, `.venv-ci`, `__pycache__`,
//! `node_modules`; and, for the citation rules only, this file, whose comments and tests
//! spell out the forms it looks for.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const SKIP_DIRS: &[&str] = &[
    ".git",
    "target",
    "runs",
    ".venv-ci",
    "__pycache__",
    "node_modules",
];
/// This file (excluded from the citation scan: it quotes the forms it rejects).
const SELF: &str = "tests/doc_citations.rs";
const OLD_PAGES: &[&str] = &["cosim-architecture.md", "damper-anfis-control.md"];
/// Machine path roots, written without slashes so this file does not match itself.
const MACHINE_ROOTS: &[&str] = &["work", "home", "root", "tmp", "Users"];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for path in entries {
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if path.is_dir() {
            if !SKIP_DIRS.contains(&name) {
                walk(&path, out);
            }
        } else {
            out.push(path);
        }
    }
}

fn files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    walk(&root(), &mut out);
    out
}

fn rel(path: &Path) -> String {
    path.strip_prefix(root())
        .unwrap_or(path)
        .display()
        .to_string()
}

fn ext(path: &Path) -> &str {
    path.extension().and_then(|e| e.to_str()).unwrap_or("")
}

/// Heading numbers of a Markdown page: `## 2.1 Title` or `## 2. Title` give `2.1` and `2`.
fn heading_numbers(text: &str) -> BTreeSet<String> {
    text.lines()
        .filter_map(|line| {
            let rest = line.trim_start_matches('#');
            if rest.len() == line.len() || !rest.starts_with(' ') {
                return None;
            }
            let token = rest.split_whitespace().next()?;
            let number = section_number(token.trim_end_matches('.'))?;
            (number.len() == token.trim_end_matches('.').len()).then_some(number)
        })
        .collect()
}

/// The leading section number of `s` (`3.3-3.4` gives `3.3`; trailing dots dropped).
fn section_number(s: &str) -> Option<String> {
    let end = s
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(s.len());
    let n = s[..end].trim_end_matches('.');
    (!n.is_empty() && n.starts_with(|c: char| c.is_ascii_digit())).then(|| n.to_owned())
}

/// Skips blanks, at most one line break and a comment marker after it; returns the rest.
fn skip_separator(s: &str) -> &str {
    let s = s.trim_start_matches([' ', '\t']);
    let Some(next_line) = s.strip_prefix('\n') else {
        return s;
    };
    let t = next_line.trim_start_matches([' ', '\t']);
    let t = ["//!", "///", "//", "#", "*"]
        .iter()
        .find_map(|m| t.strip_prefix(m))
        .unwrap_or(t);
    t.trim_start_matches([' ', '\t'])
}

fn line_of(text: &str, byte: usize) -> usize {
    text[..byte].matches('\n').count() + 1
}

/// A `<name>.md` reference found in a text: byte offset, page name, whether `docs/` precedes
/// it, and the section number after `§`, if any (`Some("")` for a `§` with no number).
struct Reference {
    at: usize,
    page: String,
    docs_prefix: bool,
    section: Option<String>,
}

fn md_references(text: &str) -> Vec<Reference> {
    let mut out = Vec::new();
    for (at, _) in text.match_indices(".md") {
        let before = &text[..at];
        let start = before
            .char_indices()
            .rev()
            .find(|&(_, c)| !(c.is_ascii_alphanumeric() || c == '-' || c == '_'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        let page = &text[start..at];
        let after = &text[at + 3..];
        if page.is_empty() || after.starts_with(|c: char| c.is_ascii_alphanumeric()) {
            continue;
        }
        let docs_prefix = before[..start].ends_with("docs/");
        let rest = skip_separator(after.strip_prefix('`').unwrap_or(after));
        let section = rest
            .strip_prefix('§')
            .map(|s| section_number(s.trim_start()).unwrap_or_default());
        out.push(Reference {
            at: start,
            page: page.to_owned(),
            docs_prefix,
            section,
        });
    }
    out
}

/// Occurrences of the word "spec" (any case, optionally "spec's") directly before `§`.
fn stale_spec_citations(text: &str) -> Vec<usize> {
    let lower = text.to_ascii_lowercase();
    let mut out = Vec::new();
    for (at, _) in lower.match_indices("spec") {
        let word_start = at == 0 || !lower[..at].ends_with(|c: char| c.is_ascii_alphanumeric());
        let after = lower[at + 4..]
            .strip_prefix("'s")
            .unwrap_or(&lower[at + 4..]);
        if word_start && skip_separator(after).starts_with('§') {
            out.push(at);
        }
    }
    out
}

fn docs_headings() -> BTreeMap<String, BTreeSet<String>> {
    let dir = root().join("docs");
    let mut pages = BTreeMap::new();
    for entry in fs::read_dir(&dir)
        .expect("docs/ exists")
        .filter_map(Result::ok)
    {
        let path = entry.path();
        if ext(&path) == "md" {
            let name = path.file_stem().and_then(|s| s.to_str()).unwrap_or("");
            let text = fs::read_to_string(&path).expect("docs page is UTF-8");
            pages.insert(name.to_owned(), heading_numbers(&text));
        }
    }
    pages
}

fn citation_problems() -> (Vec<String>, usize) {
    let pages = docs_headings();
    let mut problems = Vec::new();
    let mut checked = 0;
    for path in files() {
        if !matches!(ext(&path), "rs" | "md") {
            continue;
        }
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        let name = rel(&path);
        if name == SELF {
            continue;
        }
        let in_docs = name.starts_with("docs/") || name.starts_with("docs\\");
        for r in md_references(&text) {
            let where_ = format!("{name}:{}", line_of(&text, r.at));
            let cited = r.docs_prefix || (in_docs && r.section.is_some());
            if OLD_PAGES.contains(&format!("{}.md", r.page).as_str()) && !r.docs_prefix {
                problems.push(format!("{where_}: out-of-tree page {}.md", r.page));
                continue;
            }
            if !cited {
                if r.section.is_some() {
                    problems.push(format!("{where_}: cite as docs/{}.md §N", r.page));
                }
                continue;
            }
            checked += 1;
            let Some(headings) = pages.get(&r.page) else {
                problems.push(format!("{where_}: docs/{}.md does not exist", r.page));
                continue;
            };
            match r.section.as_deref() {
                Some("") => problems.push(format!("{where_}: § without a section number")),
                Some(n) if !headings.contains(n) => {
                    problems.push(format!("{where_}: docs/{}.md has no heading {n}", r.page))
                }
                _ => {}
            }
        }
        for at in stale_spec_citations(&text) {
            problems.push(format!(
                "{name}:{}: \"spec §\" citation (cite docs/<page>.md §N)",
                line_of(&text, at)
            ));
        }
        for (at, _) in text.match_indices("shared/spec/") {
            problems.push(format!(
                "{name}:{}: out-of-tree spec path",
                line_of(&text, at)
            ));
        }
    }
    (problems, checked)
}

#[test]
fn every_docs_citation_names_an_existing_page_and_heading() {
    let (problems, checked) = citation_problems();
    assert!(
        checked > 100,
        "only {checked} citations found: is the walk broken?"
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_checker_sees_good_and_bad_citations() {
    let refs = md_references("see `docs/vehicle-model.md` §2.1 and docs/anfis.md\n//! §3.2.");
    let got: Vec<_> = refs
        .iter()
        .map(|r| (r.page.as_str(), r.docs_prefix, r.section.as_deref()))
        .collect();
    assert_eq!(
        got,
        [
            ("vehicle-model", true, Some("2.1")),
            ("anfis", true, Some("3.2"))
        ]
    );
    let bare = md_references("(vehicle-model.md §5)");
    assert!(!bare[0].docs_prefix && bare[0].section.as_deref() == Some("5"));
    assert_eq!(
        stale_spec_citations("spec §2.1, Spec §3, the spec's §8, spec\n/// §1").len(),
        4
    );
    assert!(stale_spec_citations("the paper's §3, respec §2, ISO §6.2.1").is_empty());
    let h = heading_numbers("# Title\n## 2. Params\n### 2.1 Geometry\n#### 10.4.1 x\n## Notes 3\n");
    assert_eq!(
        h,
        BTreeSet::from(["2".into(), "2.1".into(), "10.4.1".into()])
    );
}

/// The comment part of a Rust source line: from the first `//` outside a string literal.
fn rust_comment(line: &str) -> Option<&str> {
    let bytes = line.as_bytes();
    let mut in_str = false;
    let mut i = 0;
    while i + 1 < bytes.len() {
        match bytes[i] {
            b'\\' if in_str => i += 1,
            b'"' => in_str = !in_str,
            b'/' if !in_str && bytes[i + 1] == b'/' => return Some(&line[i..]),
            _ => {}
        }
        i += 1;
    }
    None
}

fn machine_paths(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for root in MACHINE_ROOTS {
        let needle = format!("/{root}/");
        for (at, _) in text.match_indices(&needle) {
            let path_start =
                !text[..at].ends_with(|c: char| c.is_ascii_alphanumeric() || "_-.~/".contains(c));
            if path_start {
                let end = text[at..]
                    .find(|c: char| c.is_whitespace() || "`'\")]".contains(c))
                    .map_or(text.len(), |e| at + e);
                out.push(text[at..end].to_owned());
            }
        }
    }
    out
}

fn checked_text(path: &Path, text: &str) -> Option<String> {
    let name = rel(path);
    let comment_lines = |text: &str| {
        text.lines()
            .map(|l| {
                let t = l.trim_start();
                if t.starts_with('#') || t.starts_with("//") {
                    l
                } else {
                    ""
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    match ext(path) {
        "md" => Some(text.to_owned()),
        "rs" => Some(
            text.lines()
                .map(|l| rust_comment(l).unwrap_or(""))
                .collect::<Vec<_>>()
                .join("\n"),
        ),
        "toml" | "json5" | "sh" | "py" | "yml" | "yaml" => Some(comment_lines(text)),
        _ if name.starts_with(".ci/") => Some(comment_lines(text)),
        _ => None,
    }
}

#[test]
fn no_absolute_machine_path_in_comments_or_docs() {
    let mut problems = Vec::new();
    for path in files() {
        let Ok(text) = fs::read_to_string(&path) else {
            continue;
        };
        let Some(checked) = checked_text(&path, &text) else {
            continue;
        };
        for (n, line) in checked.lines().enumerate() {
            for p in machine_paths(line) {
                problems.push(format!("{}:{}: {p}", rel(&path), n + 1));
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_path_rule_flags_machine_paths_only() {
    let slash = "/";
    let hit = format!("see {slash}tmp{slash}x and ({slash}home{slash}me{slash}f)");
    assert_eq!(machine_paths(&hit).len(), 2);
    let miss = format!("https://h{slash}home{slash}x ./tmp{slash}y crates{slash}tmp{slash}z");
    assert!(machine_paths(&miss).is_empty());
    assert_eq!(rust_comment("let p = \"a//b\"; // note"), Some("// note"));
    assert_eq!(rust_comment("let p = 1;"), None);
}
