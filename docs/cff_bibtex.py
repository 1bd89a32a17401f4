"""BibTeX entries from a ``CITATION.cff`` file: the software, then each of its references.

    python docs/cff_bibtex.py [CITATION.cff]

The docs build (``docs/conf.py``) writes them into the How to cite page, so that the BibTeX
shown is never a copy that drifts from ``CITATION.cff``. Only the fields clrough's file uses
are mapped (title, authors, version, year, journal, DOI, URL, licence); a field outside them
is left out, not guessed.
"""

from __future__ import annotations

import re
import sys
import unicodedata
from pathlib import Path

import yaml

FIELDS = {"title": "title", "version": "version", "year": "year", "journal": "journal",
          "doi": "doi", "url": "url", "repository-code": "url", "license": "note"}
"""CFF key -> BibTeX field (the licence goes into ``note``)."""


def _name(person: dict) -> str:
    """One author as BibTeX writes it: ``Family, Given``, or an entity's name in braces."""
    if "family-names" in person:
        given = person.get("given-names")
        return f"{person['family-names']}, {given}" if given else person["family-names"]
    return "{" + person["name"] + "}"


def _key(entry: dict, fallback: str) -> str:
    """A citation key: the first author's family name (ASCII) and the first title word."""
    first = (entry.get("authors") or [{}])[0]
    family = first.get("family-names", "")
    word = re.sub(r"\W", "", entry.get("title", "").split()[0]) if entry.get("title") else ""
    ascii_key = unicodedata.normalize("NFKD", f"{family}{word}").encode("ascii", "ignore")
    return re.sub(r"[^A-Za-z0-9]", "", ascii_key.decode()).lower() or fallback


def entry(data: dict, kind: str, fallback: str) -> str:
    """One BibTeX entry of a CFF record (the file itself or one of its references)."""
    fields = {}
    if data.get("authors"):
        fields["author"] = " and ".join(_name(p) for p in data["authors"])
    for cff, bib in FIELDS.items():
        if cff in data and bib not in fields:
            value = " ".join(str(data[cff]).split())
            fields[bib] = f"licence {value}" if cff == "license" else value
    if "year" not in fields and "date-released" in data:
        fields["year"] = str(data["date-released"])[:4]
    body = ",\n".join(f"  {k} = {{{v}}}" for k, v in fields.items())
    return f"@{kind}{{{_key(data, fallback)},\n{body}\n}}\n"


def bibtex(path: str | Path) -> str:
    """The BibTeX of ``path``: ``@software`` for the file, then one entry per reference."""
    data = yaml.safe_load(Path(path).read_text("utf-8"))
    kinds = {"article": "article", "software": "software", "book": "book"}
    out = [entry(data, "software", "software")]
    for i, ref in enumerate(data.get("references", [])):
        out.append(entry(ref, kinds.get(ref.get("type"), "misc"), f"reference{i + 1}"))
    return "\n".join(out)


if __name__ == "__main__":
    sys.stdout.write(bibtex(sys.argv[1] if len(sys.argv) > 1 else "CITATION.cff"))
