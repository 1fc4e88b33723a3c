#!/usr/bin/env python3
"""Checks the documentation's links and the README's length (ctest docs_links).

usage: check_docs.py ROOT [--max-readme-lines N]
       check_docs.py --self-test

Every relative link or image in README.md, CHANGELOG.md and docs/**/*.md must name a file or folder
that exists, and a '#anchor' must name a heading of the target (GitHub's rule: lower case, spaces to
'-', punctuation other than '-' and '_' dropped). Links to http(s) and mailto are not followed (no
network). The README may have at most N lines (default 220). Prints one line per problem, exit 1.
"""
import os
import re
import sys
import tempfile

LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
FENCE = re.compile(r"^\s*```")


def slug(heading):
    s = heading.strip().lower()
    s = re.sub(r"[^\w\- ]", "", s)
    return s.replace(" ", "-")


def anchors(path):
    out, seen = set(), {}
    in_fence = False
    with open(path, encoding="utf-8") as f:
        for line in f:
            if FENCE.match(line):
                in_fence = not in_fence
                continue
            if in_fence:
                continue
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if m:
                base = slug(m.group(2))
                n = seen.get(base, 0)
                seen[base] = n + 1
                out.add(base if n == 0 else "%s-%d" % (base, n))
    return out


def links(path):
    in_fence = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if FENCE.match(line):
                in_fence = not in_fence
                continue
            if in_fence:
                continue
            line = re.sub(r"`[^`]*`", "", line)  # code spans hold no links
            for m in LINK.finditer(line):
                yield number, m.group(1)


def check(root, max_readme_lines):
    problems = []
    files = [os.path.join(root, "README.md"), os.path.join(root, "CHANGELOG.md")]
    for d, _, names in os.walk(os.path.join(root, "docs")):
        files += [os.path.join(d, n) for n in sorted(names) if n.endswith(".md")]
    for path in files:
        if not os.path.exists(path):
            problems.append("%s: missing" % os.path.relpath(path, root))
            continue
        rel = os.path.relpath(path, root)
        for number, target in links(path):
            if re.match(r"^(https?:|mailto:)", target):
                continue
            file_part, _, anchor = target.partition("#")
            dest = path if file_part == "" else os.path.normpath(
                os.path.join(os.path.dirname(path), file_part))
            if not os.path.exists(dest):
                problems.append("%s:%d: '%s': no such file" % (rel, number, target))
                continue
            if anchor and dest.endswith(".md") and anchor not in anchors(dest):
                problems.append("%s:%d: '%s': no heading '#%s' in %s"
                                % (rel, number, target, anchor, os.path.relpath(dest, root)))
    readme = os.path.join(root, "README.md")
    if os.path.exists(readme):
        with open(readme, encoding="utf-8") as f:
            n = sum(1 for _ in f)
        if n > max_readme_lines:
            problems.append("README.md: %d lines, more than %d (a front page: details go to docs/)"
                            % (n, max_readme_lines))
    return problems


def self_test():
    with tempfile.TemporaryDirectory() as root:
        os.makedirs(os.path.join(root, "docs"))
        with open(os.path.join(root, "docs", "a.md"), "w") as f:
            f.write("# A page\n## What `x` does: y\n```\n# not a heading\n[no](nowhere.md)\n```\n")
        with open(os.path.join(root, "CHANGELOG.md"), "w") as f:
            f.write("# Changelog\n[ok](docs/a.md#a-page) [web](https://example.org/x)\n")
        with open(os.path.join(root, "README.md"), "w") as f:
            f.write("[ok](docs/a.md#what-x-does-y) ![img](docs/missing.png)\n"
                    "[bad anchor](docs/a.md#not-a-heading) [self](#nothing)\n`[code](gone.md)`\n"
                    + "line\n" * 5)
        got = check(root, 4)
    expected = ["README.md:1: 'docs/missing.png': no such file",
                "README.md:2: 'docs/a.md#not-a-heading': no heading '#not-a-heading' in docs/a.md",
                "README.md:2: '#nothing': no heading '#nothing' in README.md",
                "README.md: 8 lines, more than 4 (a front page: details go to docs/)"]
    if sorted(got) != sorted(expected):
        print("self-test failed:\n  got      %s\n  expected %s" % (got, expected))
        return 1
    print("self-test: the %d planted problems reported, nothing else" % len(expected))
    return 0


def main(argv):
    if argv[1:] == ["--self-test"]:
        return self_test()
    if len(argv) < 2:
        print(__doc__)
        return 2
    limit = 220
    if "--max-readme-lines" in argv:
        limit = int(argv[argv.index("--max-readme-lines") + 1])
    problems = check(argv[1], limit)
    for p in problems:
        print(p)
    if not problems:
        print("docs: every link resolves; README within %d lines" % limit)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
