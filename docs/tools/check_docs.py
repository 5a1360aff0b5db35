#!/usr/bin/python3
"""Checks that smarticles' documentation stands alone.

    check_docs.py ROOT [--allow-spec FILE ...]

For every Markdown file of the repository (README.md, CHANGELOG.md, docs/,
examples/; build folders are skipped): every relative link and image must
name a file or folder inside the repository, a link to a heading of a
Markdown file (`file.md#heading`, `#heading`) must name a heading that
exists, and no text may point outside the repository: no contract file of
the developers, no parent folder beside the repository, no absolute path of
this machine (the patterns are in OUTSIDE below). Links to web sites are not
fetched. Exits 1 on any failure, naming the file and line.
"""

import argparse
import pathlib
import re
import sys

LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
REF_DEF = re.compile(r"^\s*\[[^\]]+\]:\s*(\S+)", re.M)
FENCE = re.compile(r"^(```|~~~)")
OUTSIDE = [
    (re.compile(r"\bSPEC\b"), "refers to SPEC, which is not part of the repository"),
    (re.compile(r"\.\./shared|/work/|/home/|/root/"), "refers to a path outside the repository"),
]
SKIP_DIRS = {".git", "out", "node_modules"}


def markdown_files(root):
    for p in sorted(root.rglob("*.md")):
        rel = p.relative_to(root)
        # Hidden folders (.git, .cache with the sanitizer builds' oneTBB) and
        # build folders hold no documents of the project's.
        if any(part in SKIP_DIRS or part.startswith(("build", ".")) for part in rel.parts[:-1]):
            continue
        yield p


def slug(heading):
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"`([^`]*)`", r"\1", heading.strip().lower())
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", text)
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(path):
    found, seen, in_code = set(), {}, False
    for line in path.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line):
            in_code = not in_code
        if in_code:
            continue
        m = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if m:
            s = slug(m.group(1))
            n = seen.get(s, 0)
            seen[s] = n + 1
            found.add(s if n == 0 else f"{s}-{n}")
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("root", type=pathlib.Path)
    ap.add_argument("--allow-spec", nargs="*", default=[], help="files exempt from the SPEC rule")
    a = ap.parse_args()
    root = a.root.resolve()
    allow = {(root / f).resolve() for f in a.allow_spec}

    failures, links, files = 0, 0, 0
    for md in markdown_files(root):
        files += 1
        rel = md.relative_to(root)
        in_code = False
        for n, line in enumerate(md.read_text(encoding="utf-8").splitlines(), 1):
            for pattern, why in OUTSIDE:
                if md.resolve() in allow and "SPEC" in pattern.pattern:
                    continue
                if pattern.search(line):
                    print(f"{rel}:{n}: {why}: {line.strip()[:120]}")
                    failures += 1
            if FENCE.match(line):
                in_code = not in_code
            if in_code:
                continue
            targets = [m.group(1) for m in LINK.finditer(re.sub(r"`[^`]*`", "", line))]
            targets += [m.group(1) for m in REF_DEF.finditer(line)]
            for t in targets:
                if re.match(r"^[a-z][a-z0-9+.-]*:", t):  # https:, mailto:
                    continue
                links += 1
                file_part, _, anchor = t.partition("#")
                target = (md.parent / file_part).resolve() if file_part else md.resolve()
                if not target.is_relative_to(root):
                    print(f"{rel}:{n}: link '{t}' leaves the repository")
                    failures += 1
                elif not target.exists():
                    print(f"{rel}:{n}: link '{t}': no such file {target.relative_to(root)}")
                    failures += 1
                elif anchor and target.suffix == ".md" and anchor not in anchors(target):
                    print(f"{rel}:{n}: link '{t}': no heading '#{anchor}' in {target.relative_to(root)}")
                    failures += 1
    print(f"check_docs: {files} files, {links} links, {failures} failures")
    return 1 if failures or files == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
