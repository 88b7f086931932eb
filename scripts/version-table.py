"""Print a Markdown table of package versions, locked beside newest: version-table.py LOCKED NEWEST.

Both files are `pip list --format=freeze` output; packages whose versions differ come first."""

import sys
from pathlib import Path


def versions(path: str) -> dict[str, str]:
    """name -> version from a freeze list."""
    out = {}
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        name, sep, version = line.strip().partition("==")
        if sep:
            out[name.lower()] = version
    return out


def main() -> None:
    """Write the table to standard output."""
    locked, newest = versions(sys.argv[1]), versions(sys.argv[2])
    names = sorted(set(locked) | set(newest), key=lambda n: (locked.get(n) == newest.get(n), n))
    same = sum(locked.get(n) == newest.get(n) for n in names)
    print(f"{len(names)} packages, {same} at the same version, {len(names) - same} differ.\n")
    print("| package | locked (uv.lock) | newest allowed by pyproject.toml | |")
    print("|---|---|---|---|")
    for n in names:
        a, b = locked.get(n, "-"), newest.get(n, "-")
        print(f"| {n} | {a} | {b} | {'' if a == b else 'differs'} |")


if __name__ == "__main__":
    main()
