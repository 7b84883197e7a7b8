#!/usr/bin/env python3
"""Holds a folder of C++ to small pieces: no function longer than --max-function lines and no
file longer than --max-file lines. Prints every one over, and the longest functions; exit 1 when
any is over. Braces are matched on the code with comments, strings and characters removed; a
function is a brace block opened at namespace or class level after a parenthesised signature
(lambdas and blocks inside it count towards it)."""
import argparse
import pathlib
import re
import sys

SOURCE = (".cpp", ".hpp", ".cc", ".h")


def strip(text: str) -> str:
    """The text with comments, string and character literals blanked (newlines kept)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith("//", i):
            j = text.find("\n", i)
            i = n if j < 0 else j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append("\n" * text.count("\n", i, j))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            end = text.find(")" + (m.group(1) if m else "") + '"', i)
            end = n if end < 0 else end + len(m.group(1) if m else "") + 2
            out.append('""' + "\n" * text.count("\n", i, end))
            i = end
        elif c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            out.append(c + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def functions(text: str):
    """(name, first line, line count) of every function body in C++ source."""
    code = strip(text)
    stack = []  # kinds of the open braces: namespace, class, function, block
    head_start = 0  # where the text before the next brace begins
    line = 1
    found = []
    for i, c in enumerate(code):
        if c == "\n":
            line += 1
        elif c == ";" and (not stack or stack[-1][0] in ("namespace", "class")):
            head_start = i + 1
        elif c == "{":
            head = code[head_start:i]
            outer = stack[-1][0] if stack else "namespace"
            if outer in ("function", "block"):
                kind = "block"
            elif re.search(r"\bnamespace\b", head) or re.search(r'extern\s*""', head):
                kind = "namespace"
            elif re.search(r"\b(struct|class|union|enum)\b[^()]*$", head):
                kind = "class"
            elif "(" in head and not re.search(r"=\s*$", head.strip()):
                kind = "function"
            else:
                kind = "block"
            name = ""
            if kind == "function":
                m = re.search(r"([~\w:<>]+)\s*\(", re.sub(r"__attribute__\s*\(\(.*?\)\)", "", head))
                name = m.group(1) if m else "?"
            stack.append((kind, line, name))
            head_start = i + 1
        elif c == "}":
            if stack:
                kind, first, name = stack.pop()
                if kind == "function":
                    found.append((name, first, line - first + 1))
            if not stack or stack[-1][0] in ("namespace", "class"):
                head_start = i + 1
    return found


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("folder", type=pathlib.Path)
    p.add_argument("--max-function", type=int, default=80)
    p.add_argument("--max-file", type=int, default=500)
    a = p.parse_args()
    over = []
    longest = []
    files = sorted(f for f in a.folder.rglob("*") if f.suffix in SOURCE)
    for f in files:
        text = f.read_text(encoding="utf-8")
        lines = text.count("\n") + (0 if text.endswith("\n") else 1)
        rel = f.relative_to(a.folder)
        if lines > a.max_file:
            over.append(f"{rel}: {lines} lines (at most {a.max_file})")
        for name, first, count in functions(text):
            longest.append((count, f"{rel}:{first} {name}"))
            if count > a.max_function:
                over.append(f"{rel}:{first}: {name} is {count} lines (at most {a.max_function})")
    longest.sort(reverse=True)
    print(f"{len(files)} files, {len(longest)} functions in {a.folder}; the longest:")
    for count, where in longest[:5]:
        print(f"  {count:4d}  {where}")
    for o in over:
        print("over:", o)
    print("code size: ok" if not over else f"code size: {len(over)} over")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
