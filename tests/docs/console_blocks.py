#!/usr/bin/env python3
"""Runs the console blocks of a Markdown page and compares their output.

    console_blocks.py PAGE.md SCRATCH_DIR

The convention (docs/development.md, "Documentation that runs"):

- A ```console block is a terminal session. Each line starting with "$ " is a
  command; the lines after it, up to the next "$ " line or the end of the
  block, are its expected output (stdout and stderr merged). A line holding
  only "..." (U+2026, the ellipsis) stands for any number of lines, so a long
  table can be cut. Nothing else is a placeholder: every other line must match
  exactly.
- Commands run one after another with bash in SCRATCH_DIR (the caller puts
  the tools on PATH and whatever the page refers to into it); `$?` in a
  command is the previous command's exit code, so "$ echo $?" checks one.
- A fenced block whose info string names a file (```json file=pipeline.json)
  is written to that file, relative to SCRATCH_DIR, before the next command.
- Other blocks (```sh, ```text, ```cpp, ...) are not run.

Prints one line per mismatch (with the page's line number) and exits 1 if
any command's output differs.
"""

import difflib
import re
import subprocess
import sys
from pathlib import Path

ELLIPSIS = "\u2026"
FENCE = re.compile(r"^(```+)\s*(\S*)(.*)$")


def parse(page):
    """Yields ("file", name, text, line) and ("command", cmd, expected, line)."""
    lines = page.read_text(encoding="utf-8").split("\n")
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        fence, lang, rest = m.groups()
        start = i + 1
        j = start
        while j < len(lines) and not lines[j].startswith(fence):
            j += 1
        body = lines[start:j]
        file_attr = re.search(r"\bfile=(\S+)", rest)
        if file_attr:
            yield ("file", file_attr.group(1), "\n".join(body) + "\n", start)
        elif lang == "console":
            command = None
            for k, line in enumerate(body):
                if line.startswith("$ "):
                    if command:
                        yield command
                    command = ("command", line[2:], [], start + k + 1)
                elif command:
                    command[2].append(line)
                else:
                    sys.exit(f"{page}:{start + k + 1}: output before the first '$ ' command")
            if command:
                yield command
        i = j + 1


def matches(expected, actual):
    """Whether `actual` lines match `expected`, an ellipsis line matching any run."""
    parts = [[]]
    for line in expected:
        if line.strip() == ELLIPSIS:
            parts.append([])
        else:
            parts[-1].append(line)
    if len(parts) == 1:
        return expected == actual
    first, last = parts[0], parts[-1]
    if actual[: len(first)] != first:
        return False
    pos = len(first)
    end = len(actual) - len(last)
    if end < pos or actual[end:] != last:
        return False
    for part in parts[1:-1]:
        # The earliest occurrence leaves the most room for the parts after it.
        for k in range(pos, end - len(part) + 1):
            if actual[k : k + len(part)] == part:
                pos = k + len(part)
                break
        else:
            return False
    return True


def main():
    page, scratch = Path(sys.argv[1]), Path(sys.argv[2])
    failures = 0
    commands = 0
    status = 0
    for item in parse(page):
        if item[0] == "file":
            _, name, text, line = item
            (scratch / name).parent.mkdir(parents=True, exist_ok=True)
            (scratch / name).write_text(text, encoding="utf-8")
            continue
        _, command, expected, line = item
        commands += 1
        run = subprocess.run(
            ["bash", "-c", f"(exit {status}); {command}"],
            cwd=scratch,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
        )
        status = run.returncode
        actual = run.stdout.decode("utf-8", "replace").split("\n")
        if actual and actual[-1] == "":
            actual.pop()
        if not matches(expected, actual):
            failures += 1
            print(f"FAIL {page}:{line}: $ {command} (exit {status})")
            for d in difflib.unified_diff(expected, actual, "page", "output", lineterm="", n=1):
                print("  | " + d)
    print(f"{page}: {commands} commands, {commands - failures} as documented, {failures} differ")
    return 1 if failures or commands == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
