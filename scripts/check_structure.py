#!/usr/bin/env python3
"""Structure checks of src/ (Python 3, no dependencies).

Reports
  (a) cycles among the top-level modules of src/ (its folders and files), from the
      `crate::…` paths in each file (`use` declarations and paths in code, `{…}` groups,
      `super::` resolved against the file's place, names re-exported at the crate root
      resolved through lib.rs's `pub use`);
  (b) files in src/ over 500 lines;
  (c) functions over 80 lines outside `#[cfg(test)]` modules;
  (d) paths under src/, shaders/, docs/ and tests/ cited in comments (of the Rust sources
      of src/, tests/, benches/ and python/src/, and of the shaders) and in the documents
      (README.md, docs/*.md) that do not exist (a path with a wildcard or placeholder,
      `tests/*.rs`, `docs/<name>.md`, `shaders/NAME.wgsl`, is not a citation of one file);
  (e) comments and documents that name an issue or pull request by number ("issue 6",
      "issue #21", "#20's"): a document says what the product does and what was measured;
  (f) fields of the configuration's stage slices (src/config/stages.rs) whose doc comment
      says more than the `--set` names of the field: a knob is described once, in the
      table of src/config/table.rs.

The library (lib.rs) and the binary (main.rs) are separate crates whose top-level modules
have distinct names, so one graph holds both; the crate roots themselves are not modules.

Usage: scripts/check_structure.py [SRC_DIR]   (default: src next to this script's folder)
Exit status: 0 when nothing is found, 1 on a finding, 2 on a usage error.
"""

import os
import re
import sys

MAX_FILE_LINES = 500
MAX_FN_LINES = 80
ROOTS = ("lib.rs", "main.rs")


def strip_code(text, keep_comments=False):
    """The text with comments, string and char literals blanked out (newlines kept), so
    that braces and paths are only the code's; with `keep_comments`, the comments alone
    (everything else blanked)."""
    out = []
    # what a comment and what the rest become
    comment = (lambda t: t) if keep_comments else (lambda t: re.sub(r"[^\n]", " ", t))
    other = (lambda t: re.sub(r"[^\n]", " ", t)) if keep_comments else (lambda t: t)
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        nxt = text[i + 1] if i + 1 < n else ""
        if c == "/" and nxt == "/":
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(comment(text[i:j]))
            i = j
        elif c == "/" and nxt == "*":
            depth, j = 1, i + 2
            while j < n and depth:
                if text.startswith("/*", j):
                    depth, j = depth + 1, j + 2
                elif text.startswith("*/", j):
                    depth, j = depth - 1, j + 2
                else:
                    j += 1
            out.append(comment(text[i:j]))
            i = j
        elif c == "r" and re.match(r'r#*"', text[i:]) and not (
            i and (text[i - 1].isalnum() or text[i - 1] == "_")
        ):
            m = re.match(r'r(#*)"', text[i:])
            end = '"' + m.group(1)
            j = text.find(end, i + len(m.group(0)))
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == '"':
            j = i + 1
            while j < n and text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            j = min(j + 1, n)
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "'":
            # a char literal ('x', '\n', '\u{1F600}'), else a lifetime or label
            m = re.match(r"'(\\u\{[0-9a-fA-F]+\}|\\.|[^\\'])'", text[i:])
            if m:
                out.append(" " * len(m.group(0)))
                i += len(m.group(0))
            else:
                out.append(other(c))
                i += 1
        else:
            out.append(other(c))
            i += 1
    return "".join(out)


def match_brace(code, open_at):
    """Index of the brace closing the one at `open_at`."""
    depth = 0
    for j in range(open_at, len(code)):
        if code[j] == "{":
            depth += 1
        elif code[j] == "}":
            depth -= 1
            if depth == 0:
                return j
    return len(code) - 1


def rust_files(src):
    for dirpath, dirnames, filenames in os.walk(src):
        dirnames.sort()
        for f in sorted(filenames):
            if f.endswith(".rs"):
                yield os.path.join(dirpath, f)


def module_path(src, path):
    """The module path of a file: src/tracker/search.rs -> [tracker, search]."""
    rel = os.path.relpath(path, src).replace(os.sep, "/")[: -len(".rs")]
    parts = rel.split("/")
    if parts[-1] == "mod":
        parts = parts[:-1]
    return parts


def split_group(body):
    """The items of a `{a::b, c, d::{e, f}}` group's body, at depth 0."""
    items, depth, cur = [], 0, []
    for ch in body:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == "," and depth == 0:
            items.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    items.append("".join(cur))
    return [i.strip() for i in items if i.strip()]


def first_segments(code, at):
    """The first path segments after `crate::` / `super::…::` ending at `at`: one name, or
    the names of a `{…}` group."""
    rest = code[at:].lstrip()
    if rest.startswith("{"):
        start = at + code[at:].index("{")
        end = match_brace(code, start)
        names = []
        for item in split_group(code[start + 1 : end]):
            m = re.match(r"(self|super|\w+)", item)
            if m:
                names.append(m.group(1))
        return names
    m = re.match(r"(\w+)", rest)
    return [m.group(1)] if m else []


def root_reexports(src):
    """Names `pub use`d at the library's root -> the module they come from."""
    path = os.path.join(src, "lib.rs")
    if not os.path.exists(path):
        return {}
    code = strip_code(open(path, encoding="utf-8").read())
    names = {}
    for m in re.finditer(r"pub\s+use\s+(\w+)::", code):
        module, at = m.group(1), m.end()
        rest = code[at:].lstrip()
        if rest.startswith("{"):
            start = at + code[at:].index("{")
            body = code[start + 1 : match_brace(code, start)]
            for item in split_group(body):
                last = re.split(r"::|\s+as\s+", item)[-1].strip()
                if re.fullmatch(r"\w+", last):
                    names[last] = module
        else:
            mm = re.match(r"[\w:]*?(\w+)\s*;", rest)
            if mm:
                names[mm.group(1)] = module
    return names


def imports(src, path, code, tops, reexports):
    """The top-level modules this file's paths name (other than its own)."""
    me = module_path(src, path)
    found = set()
    # crate::X, $crate::X, crate::{X, Y}
    for m in re.finditer(r"(?<![\w:])\$?crate\s*::\s*", code):
        for name in first_segments(code, m.end()):
            name = reexports.get(name, name)
            if name in tops:
                found.add(name)
    # super::…: resolved against the file's module path
    for m in re.finditer(r"(?<![\w:])((?:super\s*::\s*)+)", code):
        ups = m.group(1).count("super")
        # a file's own module is `me`; `super` is its parent
        base = me[: len(me) - ups]
        if base:
            found.add(base[0])
        else:
            for name in first_segments(code, m.end()):
                name = reexports.get(name, name)
                if name in tops:
                    found.add(name)
    if me:
        found.discard(me[0])
    return found


def cycles(graph):
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def one_cycle(graph, comp):
    """One concrete cycle through the component, for the report: a -> b -> … -> a."""
    comp = set(comp)
    start = min(comp)
    # breadth-first from start back to start inside the component
    prev, frontier, seen = {}, [start], {start}
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(graph.get(v, ())):
                if w not in comp:
                    continue
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return list(reversed(path)) + [start]
                if w not in seen:
                    seen.add(w)
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return sorted(comp)


def test_spans(code):
    """(start, end) character spans of `#[cfg(test)]` items (modules and functions)."""
    spans = []
    for m in re.finditer(r"#\s*\[\s*cfg\s*\(\s*test\s*\)\s*\]", code):
        b = code.find("{", m.end())
        semi = code.find(";", m.end())
        if b < 0 or (0 <= semi < b):
            continue
        spans.append((m.start(), match_brace(code, b)))
    return spans


def long_functions(code):
    """(name, first line, lines) of every function whose body is over the limit."""
    spans = test_spans(code)
    out = []
    for m in re.finditer(r"(?<![\w])fn\s+(\w+)", code):
        if any(a <= m.start() <= b for a, b in spans):
            continue
        # the body's brace: the first `{` after the signature that is not inside its
        # parentheses/generics (a `;` first means a declaration without a body)
        depth, j = 0, m.end()
        while j < len(code):
            ch = code[j]
            if ch in "(<[":
                depth += 1
            elif ch in ")>]":
                depth = max(0, depth - 1)
            elif ch == ";" and depth == 0:
                j = -1
                break
            elif ch == "{" and depth == 0:
                break
            j += 1
        if j < 0 or j >= len(code):
            continue
        end = match_brace(code, j)
        first = code.count("\n", 0, m.start()) + 1
        last = code.count("\n", 0, end) + 1
        if last - first + 1 > MAX_FN_LINES:
            out.append((m.group(1), first, last - first + 1))
    return out


# a cited path: src/…, shaders/…, docs/…, tests/… (not inside a longer path such as
# python/tests/… or ../shared/…), ending in a letter or digit
CITED = re.compile(r"(?<![\w./-])((?:src|shaders|docs|tests)/[\w./-]*[\w])")
# what makes a cited path a pattern rather than one file: a wildcard or placeholder after it
PATTERN_NEXT = ("*", "<", "{", "\u2026", "X", "N")
ISSUE = re.compile(
    r"(?i)\b(?:issues?|pull requests?|PRs?)\s*#?\d+|(?<![\w&#/])#\d{1,4}(?![\w-])"
)


def prose_files(root):
    """(path, text of its comments or whole text) of every file whose prose is checked."""
    for sub in ("src", "tests", "benches", os.path.join("python", "src")):
        for path in rust_files(os.path.join(root, sub)):
            yield path, strip_code(open(path, encoding="utf-8").read(), keep_comments=True)
    shaders = os.path.join(root, "shaders")
    for f in sorted(os.listdir(shaders)) if os.path.isdir(shaders) else []:
        if f.endswith(".wgsl"):
            path = os.path.join(shaders, f)
            yield path, strip_code(open(path, encoding="utf-8").read(), keep_comments=True)
    docs = [os.path.join(root, "README.md")]
    ddir = os.path.join(root, "docs")
    if os.path.isdir(ddir):
        docs += [os.path.join(ddir, f) for f in sorted(os.listdir(ddir)) if f.endswith(".md")]
    for path in docs:
        if os.path.exists(path):
            yield path, open(path, encoding="utf-8").read()


def prose_findings(root):
    """(file, line, what) of every missing cited path and every issue number."""
    out = []
    for path, text in prose_files(root):
        rel = os.path.relpath(path, root).replace(os.sep, "/")
        for m in CITED.finditer(text):
            cited = m.group(1).rstrip(".")
            nxt = text[m.end() : m.end() + 1]
            if nxt in PATTERN_NEXT or (nxt == "/" and text[m.end() + 1 : m.end() + 2] in PATTERN_NEXT):
                continue
            # a placeholder in capitals: shaders/NAME.wgsl
            stem = cited.rsplit("/", 1)[-1].split(".")[0]
            if stem.isupper() and not os.path.exists(os.path.join(root, cited)):
                continue
            if not os.path.exists(os.path.join(root, cited)):
                line = text.count("\n", 0, m.start()) + 1
                out.append((rel, line, f"cites {cited}, which does not exist"))
        for m in ISSUE.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            out.append((rel, line, f"names an issue: {m.group(0)!r}"))
    return out


STAGE_DOC = re.compile(r"^    /// `[\w*]+`(, `[\w*]+`)*\.$")
STAGE_FIELD = re.compile(r"^    pub (\w+): (\S+)")


def knob_findings(src):
    """(file, line, what) of every stage field described beside the table.

    A field whose type is another slice (`ConfidenceConfig`, `Pso`, …) may say what the
    slice is; a knob's doc is its `--set` name(s) alone."""
    path = os.path.join(src, "config", "stages.rs")
    if not os.path.exists(path):
        return []
    lines = open(path, encoding="utf-8").read().split("\n")
    out = []
    for i, line in enumerate(lines):
        m = STAGE_FIELD.match(line)
        if not m or m.group(2)[0].isupper() and m.group(2) not in ("Estimator", "ClustererKind", "SamplingMode", "SigmaMode"):
            continue
        j = i
        while j > 0 and lines[j - 1].startswith("    ///"):
            j -= 1
        doc = lines[j:i]
        if len(doc) != 1 or not STAGE_DOC.match(doc[0]):
            rel = os.path.relpath(path, os.path.dirname(src)).replace(os.sep, "/")
            out.append((rel, i + 1, f"field {m.group(1)}: its doc should be its --set name(s) alone"))
    return out


def main(argv):
    if len(argv) > 2 or (len(argv) == 2 and argv[1] in ("-h", "--help")):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    src = argv[1] if len(argv) == 2 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "src"
    )
    src = os.path.normpath(src)
    if not os.path.isdir(src):
        print(f"check_structure: {src}: no such folder", file=sys.stderr)
        return 2
    tops = set()
    for entry in os.listdir(src):
        p = os.path.join(src, entry)
        if entry.endswith(".rs") and entry not in ROOTS:
            tops.add(entry[:-3])
        elif os.path.isdir(p):
            tops.add(entry)
    reexports = root_reexports(src)
    graph = {t: set() for t in tops}
    findings = 0
    long_files, long_fns = [], []
    for path in rust_files(src):
        text = open(path, encoding="utf-8").read()
        rel = os.path.relpath(path, os.path.dirname(src)).replace(os.sep, "/")
        lines = text.count("\n") + (0 if text.endswith("\n") or not text else 1)
        if lines > MAX_FILE_LINES:
            long_files.append((rel, lines))
        code = strip_code(text)
        for name, line, n in long_functions(code):
            long_fns.append((rel, line, name, n))
        if os.path.basename(path) in ROOTS and os.path.dirname(path) == src:
            continue
        me = module_path(src, path)[0]
        graph[me] |= imports(src, path, code, tops, reexports)

    comps = cycles(graph)
    for comp in comps:
        print(f"cycle: {' -> '.join(one_cycle(graph, comp))} (modules {', '.join(comp)})")
    for rel, n in long_files:
        print(f"long file: {rel}: {n} lines (limit {MAX_FILE_LINES})")
    for rel, line, name, n in long_fns:
        print(f"long function: {rel}:{line}: fn {name}: {n} lines (limit {MAX_FN_LINES})")
    prose = prose_findings(os.path.dirname(src)) + knob_findings(src)
    for rel, line, what in prose:
        print(f"prose: {rel}:{line}: {what}")
    findings = len(comps) + len(long_files) + len(long_fns) + len(prose)
    if findings:
        print(
            f"check_structure: {len(comps)} cycle(s), {len(long_files)} long file(s), "
            f"{len(long_fns)} long function(s), {len(prose)} prose finding(s)"
        )
        return 1
    print(
        f"check_structure: {len(tops)} top-level modules, no cycle, no long file or function, "
        "every cited path there, no issue number"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
