"""Writes a benchmark or study table as CSV and Markdown side by side."""
from __future__ import annotations

import csv
from pathlib import Path


def write_table(rows: list[dict], stem: Path) -> None:
    """stem.csv and stem.md from a list of dict rows (columns: union of keys, in first-seen order)."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(f"{stem}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    with open(f"{stem}.md", "w") as fh:
        fh.write("| " + " | ".join(keys) + " |\n|" + "---|" * len(keys) + "\n")
        for r in rows:
            fh.write("| " + " | ".join(str(r.get(k, "")) for k in keys) + " |\n")
    print(f"wrote {stem}.csv and {stem}.md")
