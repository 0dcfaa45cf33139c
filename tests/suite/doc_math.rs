//! The LaTeX inside `$$ … $$` in doc comments is written for Markdown: rustdoc's CommonMark
//! drops the backslash of `\` + ASCII punctuation, so `\,`, `\{`, `\|` and the line break
//! `\\` are written with doubled backslashes (`\\,`, `\\\\`), and KaTeX then receives the
//! formula as meant. This test applies the rule of `docs/escape-math.py` to every source file
//! and fails on a formula that would reach KaTeX mangled; run
//! `python3 docs/escape-math.py src` to fix it.

use std::path::{Path, PathBuf};

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// Whether a run of `run` backslashes followed by `next` (`None`: the end of a line inside a
/// formula) is written for Markdown (see the rule in `docs/escape-math.py`).
fn run_ok(run: usize, next: Option<char>) -> bool {
    match next {
        Some(c) if c.is_ascii_punctuation() => run.is_multiple_of(2),
        // A backslash at the end of a line is a Markdown hard line break.
        None => run.is_multiple_of(4),
        Some(_) => !matches!(run % 4, 2 | 3),
    }
}

/// The problems in one piece of a formula on one line; `at_eol`: the piece ends the line
/// (otherwise `$$` follows it).
fn check_math(text: &str, at_eol: bool, problems: &mut Vec<String>) {
    let chars: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if chars[i] == '\\' {
            let mut j = i;
            while j < chars.len() && chars[j] == '\\' {
                j += 1;
            }
            let next = chars
                .get(j)
                .copied()
                .or(if at_eol { None } else { Some('$') });
            if !run_ok(j - i, next) {
                let tail: String = chars[i..chars.len().min(j + 8)].iter().collect();
                problems.push(format!("`{tail}`"));
            }
            i = j;
        } else {
            i += 1;
        }
    }
}

#[test]
fn doc_formulas_are_escaped_for_markdown() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    files.sort();
    let mut report = Vec::new();
    let mut formulas = 0;
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        let mut in_math = false;
        for (no, line) in text.lines().enumerate() {
            let t = line.trim_start();
            let Some(body) = t.strip_prefix("///").or_else(|| t.strip_prefix("//!")) else {
                in_math = false;
                continue;
            };
            let mut body = body;
            if in_math {
                // A formula line starting with a list marker would open a Markdown list.
                let lead = body.len() - body.trim_start_matches(' ').len();
                let rest = &body[lead..];
                if lead <= 4
                    && (rest.starts_with("+ ") || rest.starts_with("- ") || rest.starts_with("* "))
                {
                    report.push(format!(
                        "{}:{}: formula line starts a Markdown list (write `\\{}`)",
                        file.display(),
                        no + 1,
                        &rest[..1]
                    ));
                }
                if let Some(r) = rest.strip_prefix('\\')
                    && r.starts_with(['+', '-', '*'])
                {
                    body = r;
                }
            }
            let parts: Vec<&str> = body.split("$$").collect();
            for (k, part) in parts.iter().enumerate() {
                if in_math {
                    let mut problems = Vec::new();
                    check_math(part, k + 1 == parts.len(), &mut problems);
                    for p in problems {
                        report.push(format!("{}:{}: {p}", file.display(), no + 1));
                    }
                }
                if k + 1 < parts.len() {
                    in_math = !in_math;
                    formulas += usize::from(in_math);
                }
            }
        }
    }
    assert!(
        formulas > 20,
        "found only {formulas} formulas: is the scan broken?"
    );
    assert!(
        report.is_empty(),
        "formulas that Markdown would mangle before KaTeX sees them (double the backslash \
         before punctuation: `\\\\,` for `\\,`, `\\\\\\\\` for a line break; \
         `python3 docs/escape-math.py src` does it):\n{}",
        report.join("\n")
    );
}
