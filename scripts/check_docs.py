#!/usr/bin/env python3
"""Checks the documentation's links, the README's length and its figures (ctest docs_links).

usage: check_docs.py ROOT [--max-readme-lines N]
       check_docs.py --self-test

Every relative link or image in README.md, CHANGELOG.md and docs/**/*.md must name a file or folder
that exists, and a '#anchor' must name a heading of the target (GitHub's rule: lower case, spaces to
'-', punctuation other than '-' and '_' dropped). Links to http(s) and mailto are not followed (no
network). The README may have at most N lines (default 220).

The figures: every motion row of the README's table "The paper's motions" (max tilt, final CoM) and
of the full-body tables of docs/results.md (max tilt, final and max CoM error, F/T RMS) must print
the values of kDocumented in tests/humanoid/test_humanoid.cpp, the table the full-body tests
assert, and every motion of kDocumented must have its README row; results.md's push thresholds
and model error table must print kPushes and kModelError of the same file. In the section
"README figures and the tests behind them" of docs/testing.md, every test named in a table's
third column must exist: `Suite.Name` a gtest TEST of tests/, `BM_Name` a benchmark of
tests/bench/, `name` an add_test of a CMakeLists.txt, a path a file. Prints one line per
problem, exit 1.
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
    problems += check_figures(root)
    problems += check_study_figures(root)
    problems += check_test_names(root)
    return problems


TEST_FIGURES = os.path.join("tests", "humanoid", "test_humanoid.cpp")
FIGURES_SECTION = "README figures and the tests behind them"
DOCUMENTED = re.compile(r'\{"(\w+)",\s*([-\d.]+),\s*([-\d.]+),\s*([-\d.]+),\s*\{([^}]*)\}\}')


def documented_figures(root):
    """kDocumented of the full-body tests: motion -> (tilt, final mm, max mm, [rms x 4])."""
    path = os.path.join(root, TEST_FIGURES)
    if not os.path.exists(path):
        return None
    with open(path, encoding="utf-8") as f:
        text = f.read()
    start = text.find("kDocumented[]")
    end = text.find("};", start)
    if start < 0 or end < 0:
        return {}
    out = {}
    for m in DOCUMENTED.finditer(text[start:end]):
        rms = [float(v) for v in m.group(5).split(",")]
        out[m.group(1)] = (float(m.group(2)), float(m.group(3)), float(m.group(4)), rms)
    return out


def table_rows(path):
    """(line number, cells) of every Markdown table row outside code fences."""
    in_fence = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if FENCE.match(line):
                in_fence = not in_fence
                continue
            if in_fence or not line.startswith("|"):
                continue
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            yield number, cells


def motion_of(cells, known):
    m = re.match(r"^`(\w+)`", cells[0]) if cells else None
    return m.group(1) if m and m.group(1) in known else None


def check_figures(root):
    problems = []
    figures = documented_figures(root)
    readme = os.path.join(root, "README.md")
    if figures is None or not os.path.exists(readme):
        return problems
    if not figures:
        return ["%s: no kDocumented table" % TEST_FIGURES]
    seen = set()
    for number, cells in table_rows(readme):
        named = re.match(r"^`(\w+)`", cells[0]) if cells else None
        if named is None:
            continue
        motion = named.group(1)
        for cell in cells[1:]:
            m = re.match(r"^([\d.]+)°, ([\d.]+) mm$", cell)
            if m and motion not in figures:
                problems.append("README.md:%d: %s: figures no test asserts (%s has no row)"
                                % (number, motion, TEST_FIGURES))
            elif m:
                seen.add(motion)
                got = (float(m.group(1)), float(m.group(2)))
                want = figures[motion][:2]
                if got != want:
                    problems.append("README.md:%d: %s prints %s°, %s mm; %s asserts %g°, %g mm"
                                    % (number, motion, m.group(1), m.group(2), TEST_FIGURES,
                                       want[0], want[1]))
    for motion in sorted(set(figures) - seen):
        problems.append("README.md: no figures of %s, which %s asserts" % (motion, TEST_FIGURES))
    results = os.path.join(root, "docs", "results.md")
    if os.path.exists(results):
        for number, cells in table_rows(results):
            motion = motion_of(cells, figures)
            if motion is None:
                continue
            tilt = [float(c[:-1]) for c in cells if re.match(r"^[\d.]+°$", c)]
            mm = [float(c.split()[0]) for c in cells if re.match(r"^[\d.]+ mm\b", c)]
            rms = [c for c in cells if re.match(r"^\d+(, \d+)? / \d+(, \d+)? N$", c)]
            if not tilt or len(mm) < 2 or not rms:
                continue  # not a full-body figure row (e.g. the centroidal plant's)
            got_rms = [float(v) for v in re.findall(r"\d+", rms[0])]
            t, final, worst, want_rms = figures[motion]
            if (tilt[0], mm[0], mm[1]) != (t, final, worst) or \
                    got_rms != want_rms[:len(got_rms)]:
                problems.append("docs/results.md:%d: %s prints %g°, %g mm, %g mm, %s; %s asserts "
                                "%g°, %g mm, %g mm, %s" % (number, motion, tilt[0], mm[0], mm[1],
                                                           rms[0], TEST_FIGURES, t, final, worst,
                                                           want_rms))
    return problems


PUSH = re.compile(r'\{"[^"]+",\s*(true|false),\s*(-?\d+),\s*(-?\d+),\s*(true|false),\s*([\d.]+)\}')
MODEL_ERROR = re.compile(r'\{"(\w+)",((?:\s*[\d.]+,){5}\s*[\d.]+)\}')
DIRECTIONS = {(1, 0): "forward", (-1, 0): "backward", (0, 1): "sideways"}


def table_of(text, name):
    start = text.find(name + "[]")
    end = text.find("};", start)
    return text[start:end] if start >= 0 and end >= 0 else ""


def check_study_figures(root):
    """results.md's push and model error tables against kPushes and kModelError."""
    path, results = os.path.join(root, TEST_FIGURES), os.path.join(root, "docs", "results.md")
    if not os.path.exists(path) or not os.path.exists(results):
        return []
    with open(path, encoding="utf-8") as f:
        text = f.read()
    pushes = {}
    for m in PUSH.finditer(table_of(text, "kPushes")):
        case = "standing" if m.group(1) == "true" else "walking"
        key = (case, m.group(4) == "true", DIRECTIONS[(int(m.group(2)), int(m.group(3)))])
        pushes[key] = float(m.group(5))
    model = {m.group(1): [float(v) for v in m.group(2).split(",")]
             for m in MODEL_ERROR.finditer(table_of(text, "kModelError"))}
    problems, header, seen = [], None, set()
    for number, cells in table_rows(results):
        if cells and cells[0].startswith("Largest survived push"):
            header = cells[1:]
            continue
        label = cells[0] if cells else ""
        case = next((c for c in ("standing", "walking") if label.startswith(c)), None)
        if header and case and re.search(r"stabilizer (on|off)", label):
            feedback = "stabilizer on" in label
            for direction, cell in zip(header, cells[1:]):
                want = pushes.get((case, feedback, direction))
                if want is None:
                    if not (case == "walking" and not feedback and cell == "falls unpushed"):
                        problems.append("docs/results.md:%d: %s %s: no kPushes row asserts '%s'"
                                        % (number, label, direction, cell))
                    continue
                seen.add((case, feedback, direction))
                if not re.match(r"^[\d.]+$", cell) or float(cell) != want:
                    problems.append("docs/results.md:%d: %s %s prints %s; %s asserts %g"
                                    % (number, label, direction, cell, TEST_FIGURES, want))
        named = re.match(r"^`(\w+)`$", label)
        if named and named.group(1) in model:
            found = [re.search(r"([\d.]+)°, (?:final )?([\d.]+) mm", c) for c in cells[1:]]
            if len(cells) != 4 or not all(found):
                continue  # a row of another table (the centroidal plant's)
            got = [float(v) for m in found for v in m.groups()]
            seen.add(named.group(1))
            if got != model[named.group(1)]:
                problems.append("docs/results.md:%d: %s prints %s; %s asserts %s"
                                % (number, named.group(1), " | ".join(cells[1:]), TEST_FIGURES,
                                   model[named.group(1)]))
    for key in sorted(set(pushes) - seen, key=str):
        problems.append("docs/results.md: no push figure for %s, which %s asserts"
                        % (" ".join(str(k) for k in key), TEST_FIGURES))
    for motion in sorted(set(model) - seen):
        problems.append("docs/results.md: no model error row of %s, which %s asserts"
                        % (motion, TEST_FIGURES))
    return problems


def test_sources(root):
    text = []
    for d, _, names in os.walk(os.path.join(root, "tests")):
        for n in sorted(names):
            if n.endswith((".cpp", ".hpp", ".txt", ".cmake", ".py")):
                with open(os.path.join(d, n), encoding="utf-8", errors="replace") as f:
                    text.append((os.path.relpath(os.path.join(d, n), root), f.read()))
    return text


def ctest_names(cmake):
    """A matcher of the add_test names: literal, or with ${var} standing for a word."""
    patterns = []
    for m in re.finditer(r"\badd_test\(\s*NAME\s+([^\s)]+)", cmake):
        parts = re.split(r"\$\{\w+\}", m.group(1))
        patterns.append(re.compile("^" + r"\w+".join(re.escape(p) for p in parts) + "$"))

    class Names:
        def __contains__(self, name):
            return any(p.match(name) for p in patterns)
    return Names()


def check_test_names(root):
    path = os.path.join(root, "docs", "testing.md")
    if not os.path.exists(path):
        return []
    problems, in_section, found, names = [], False, False, []
    in_fence = False
    with open(path, encoding="utf-8") as f:
        for number, line in enumerate(f, 1):
            if FENCE.match(line):
                in_fence = not in_fence
            if in_fence:
                continue
            m = re.match(r"^(#{1,6})\s+(.*?)\s*$", line)
            if m:
                in_section = m.group(2) == FIGURES_SECTION
                found = found or in_section
                continue
            if not in_section or not line.startswith("|"):
                continue
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
            if len(cells) < 3 or re.match(r"^-+$", cells[2]) or cells[2].lower() == "test":
                continue
            names += [(number, n) for n in re.findall(r"`([^`]+)`", cells[2])]
    if not found:
        return ["docs/testing.md: no section '%s'" % FIGURES_SECTION]
    sources = test_sources(root)
    cmake = []
    for d, dirs, files in os.walk(root):
        dirs[:] = [x for x in dirs if not x.startswith(".") and x not in ("build", "out")]
        if "CMakeLists.txt" in files:
            with open(os.path.join(d, "CMakeLists.txt"), encoding="utf-8") as f:
                cmake.append(f.read())
    known_ctests = ctest_names("\n".join(cmake))
    for number, name in names:
        if re.match(r"^[A-Za-z]\w*\.\w+$", name):
            suite, test = name.split(".")
            pattern = re.compile(r"\bTEST(_P|_F)?\(\s*%s\s*,\s*%s\s*\)" % (suite, test))
            ok = any(pattern.search(t) for p, t in sources if p.endswith(".cpp"))
        elif re.match(r"^BM_\w+$", name):
            ok = any(re.search(r"\bBENCHMARK\(\s*%s\s*\)" % name, t) for p, t in sources
                     if p.startswith(os.path.join("tests", "bench")))
        elif re.match(r"^[a-z][a-z0-9_]*$", name):
            ok = name in known_ctests
        elif "/" in name and " " not in name:
            ok = os.path.exists(os.path.join(root, name))
        else:
            continue  # a command line, not a test name
        if not ok:
            problems.append("docs/testing.md:%d: '%s': no such test" % (number, name))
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
    planted = len(expected)
    # The figures and the test names: a README figure and a results.md figure off the test's
    # table, a motion of the table without its README row, a missing gtest, benchmark, ctest and
    # file; the names that exist and a command line pass.
    with tempfile.TemporaryDirectory() as root:
        os.makedirs(os.path.join(root, "docs"))
        os.makedirs(os.path.join(root, "tests", "humanoid"))
        os.makedirs(os.path.join(root, "tests", "bench"))
        with open(os.path.join(root, TEST_FIGURES), "w") as f:
            f.write('constexpr MotionFigures kDocumented[] = {\n'
                    '    {"walk", 0.88, 0.8, 16.7, {88, 82, 0, 0}},\n'
                    '    {"climb", 1.44, 5.1, 27.0, {114, 144, 112, 109}},\n'
                    '    {"swing", 3.44, 4.4, 21.6, {47, 50, 110, 109}},\n};\n'
                    'TEST(Humanoid, Walks) {}\n'
                    'constexpr PushThreshold kPushes[] = {\n'
                    '    {"standing forward", true, 1, 0, true, 0.43},\n'
                    '    {"walking forward", false, 1, 0, true, 0.40},\n};\n'
                    'constexpr ModelErrorFigures kModelError[] = {\n'
                    '    {"walk", 0.84, 12.7, 0.95, 11.3, 1.92, 11.6},\n};\n')
        with open(os.path.join(root, "tests", "bench", "bench.cpp"), "w") as f:
            f.write("BENCHMARK(BM_Step);\n")
        with open(os.path.join(root, "tests", "CMakeLists.txt"), "w") as f:
            f.write("add_test(NAME ladder_runs COMMAND x)\n"
                    "add_test(NAME python_${name} COMMAND x)\n")
        with open(os.path.join(root, "CHANGELOG.md"), "w") as f:
            f.write("# Changelog\n")
        with open(os.path.join(root, "README.md"), "w") as f:
            f.write("| Motion | Figures |\n|---|---|\n| `walk` | 0.88°, 0.8 mm |\n"
                    "| `climb` (x) | 1.42°, 5.1 mm |\n| `other` | 1.00°, 1.0 mm |\n")
        with open(os.path.join(root, "docs", "results.md"), "w") as f:
            f.write("| M | tilt | final | max | rms |\n|---|---|---|---|---|\n"
                    "| `walk` (8 steps) | 0.88° | 0.8 mm | 16.7 mm | 88 / 82 N |\n"
                    "| `climb` | 1.44° | 5.1 mm | 27.0 mm | 114, 144 / 112, 100 N |\n"
                    "| `swing` | 0.4 mm | 4.3 µs |\n"
                    "| Largest survived push [m/s] | forward |\n|---|---|\n"
                    "| standing, stabilizer on | 0.43 |\n| walking, stabilizer on | 0.41 |\n"
                    "| walking, stabilizer off | falls unpushed |\n"
                    "| Motion | -10 % | +10 % | noise |\n|---|---|---|---|\n"
                    "| `walk` | stands, tilt 0.84°, final 12.7 mm | 0.95°, 11.3 mm "
                    "| 1.92°, 11.7 mm |\n")
        with open(os.path.join(root, "docs", "testing.md"), "w") as f:
            f.write("# Testing\n## %s\n| Figure | Section | Test | Tolerance |\n|---|---|---|---|\n"
                    "| a | b | `Humanoid.Walks`, `BM_Step`, `ladder_runs`, `python_x`, "
                    "`tests/CMakeLists.txt` | c |\n"
                    "| a | b | `Humanoid.Runs`, `BM_Jump`, `ladder_walks`, `tests/none.cpp` | c |\n"
                    "| a | b | `mcpc-latency --repeat 10` | c |\n## Other\n"
                    "| a | b | `Not.Checked` | c |\n" % FIGURES_SECTION)
        got = check(root, 220)
    expected = [
        "README.md:4: climb prints 1.42°, 5.1 mm; %s asserts 1.44°, 5.1 mm" % TEST_FIGURES,
        "README.md: no figures of swing, which %s asserts" % TEST_FIGURES,
        "README.md:5: other: figures no test asserts (%s has no row)" % TEST_FIGURES,
        "docs/results.md:4: climb prints 1.44°, 5.1 mm, 27 mm, 114, 144 / 112, 100 N; %s asserts "
        "1.44°, 5.1 mm, 27 mm, [114.0, 144.0, 112.0, 109.0]" % TEST_FIGURES,
        "docs/results.md:9: walking, stabilizer on forward prints 0.41; %s asserts 0.4"
        % TEST_FIGURES,
        "docs/results.md:13: walk prints stands, tilt 0.84°, final 12.7 mm | 0.95°, 11.3 mm | "
        "1.92°, 11.7 mm; %s asserts [0.84, 12.7, 0.95, 11.3, 1.92, 11.6]" % TEST_FIGURES,
        "docs/testing.md:6: 'Humanoid.Runs': no such test",
        "docs/testing.md:6: 'BM_Jump': no such test",
        "docs/testing.md:6: 'ladder_walks': no such test",
        "docs/testing.md:6: 'tests/none.cpp': no such test"]
    if sorted(got) != sorted(expected):
        print("self-test failed:\n  got      %s\n  expected %s" % (got, expected))
        return 1
    planted += len(expected)
    print("self-test: the %d planted problems reported, nothing else" % planted)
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
