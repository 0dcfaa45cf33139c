#!/usr/bin/env python3
"""Escapes the LaTeX inside `$$ … $$` in Rust doc comments so that Markdown hands KaTeX the
formula unchanged (see the README, "Documentation and equations").

rustdoc's Markdown (CommonMark) reads `\\` + ASCII punctuation as an escape and drops the
backslash, so `\\,`, `\\;`, `\\{`, `\\}`, `\\|` and the line break `\\\\` must be written with
their backslashes doubled; a backslash at the end of a line is a hard line break, so a
control space `\\ ` there moves to the start of the next line; a formula line that starts
with `+ `, `- ` or `* ` would open a list and gets a Markdown escape `\\+`. Already
escaped text is left alone, so the script can be run again on the whole tree (it is
idempotent):

    python3 docs/escape-math.py src            # rewrite in place
    python3 docs/escape-math.py --check src    # list what it would change, exit 1 if any

`tests/suite/doc_math.rs` runs the same check on every `cargo test`.
"""
import pathlib
import re
import string
import sys

PUNCT = set(string.punctuation)
DOC = re.compile(r"^(\s*(?:///|//!))(.*)$")
# A list marker after at most 3 spaces of indentation (plus the one after `///`).
LIST_START = re.compile(r"^( {0,4})\\?([-+*])(\s)")


def fix_run(run, nxt):
    """The escaped length of a run of `run` backslashes followed by the character `nxt`
    (`None` at the end of a line inside a formula)."""
    if nxt is not None and nxt in PUNCT:
        # Markdown turns 2m backslashes into m; an odd run is raw LaTeX.
        return 2 * run if run % 2 == 1 else run
    if nxt is None:
        # At the end of a line (an odd run was already split off by the caller, see
        # fix_file): a LaTeX line break `\\` is written `\\\\`.
        return 2 * run if run % 4 == 2 else run
    # Before a letter, digit, space or the end of the line Markdown keeps a lone backslash:
    # raw LaTeX with m backslashes needs 2m (m even) or 2m - 1 (m odd); escaped text has a
    # run of 0 or 1 modulo 4.
    if run % 4 in (2, 3):
        return 2 * run if run % 2 == 0 else 2 * run - 1
    return run


def fix_math(text, at_eol):
    out, i = [], 0
    while i < len(text):
        if text[i] == "\\":
            j = i
            while j < len(text) and text[j] == "\\":
                j += 1
            # A part that ends before `$$` is followed by `$`.
            nxt = text[j] if j < len(text) else (None if at_eol else "$")
            out.append("\\" * fix_run(j - i, nxt))
            i = j
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


def fix_file(text):
    lines = text.split("\n")
    in_math = False
    carry = False
    for n, line in enumerate(lines):
        m = DOC.match(line)
        if not m:
            in_math = False
            carry = False
            continue
        marker, body = m.group(1), m.group(2)
        lead = ""
        if in_math:
            # A continuation line of a display formula must not open a Markdown list: the
            # marker gets a Markdown escape (`\+`, which Markdown turns back into `+`).
            lm = LIST_START.match(body)
            if lm:
                lead = lm.group(1) + "\\" + lm.group(2) + lm.group(3)
                body = body[lm.end():]
            if carry:
                # The control space `\ ` split off the end of the previous line.
                spaces = len(body) - len(body.lstrip(" "))
                body = body[:spaces] + "\\ " + body[spaces:]
        carry = False
        parts = body.split("$$")
        for k in range(len(parts)):
            if in_math:
                at_eol = k == len(parts) - 1
                part = parts[k]
                if at_eol:
                    # A backslash at the end of a line is a Markdown hard line break: an
                    # odd run ends in a control space `\ `, moved to the next line.
                    run = len(part) - len(part.rstrip("\\"))
                    if run % 2 == 1:
                        part = part[:-1]
                        carry = True
                parts[k] = fix_math(part, at_eol)
            if k < len(parts) - 1:
                in_math = not in_math
        lines[n] = marker + lead + "$$".join(parts)
    return "\n".join(lines)


def main(argv):
    check = "--check" in argv
    roots = [a for a in argv if a != "--check"] or ["src"]
    changed = 0
    for root in roots:
        p = pathlib.Path(root)
        files = [p] if p.is_file() else sorted(p.rglob("*.rs"))
        for f in files:
            old = f.read_text()
            new = fix_file(old)
            if new != old:
                changed += 1
                if check:
                    for a, b in zip(old.split("\n"), new.split("\n")):
                        if a != b:
                            print(f"{f}: {a.strip()}\n  should be: {b.strip()}")
                else:
                    f.write_text(new)
                    print(f"escaped {f}")
    return 1 if check and changed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
