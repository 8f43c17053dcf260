"""The book's citations: every {cite} key exists in book/references.bib, and the methods of the UQ chapters are
cited on the pages that use them (read from the notebooks' markdown cells; no build needed)."""

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
CITE = re.compile(r"\{cite(?::[a-z]+)?\}`([^`]+)`")


def _bib_keys():
    return set(re.findall(r"^@\w+\{([^,\s]+),", (BOOK / "references.bib").read_text(), flags=re.M))


def _markdown(path: Path) -> str:
    if path.suffix == ".md":
        return path.read_text()
    nb = json.loads(path.read_text())
    return "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


def _cited(path: Path) -> set:
    return {k.strip() for m in CITE.findall(_markdown(path)) for k in m.split(",")}


def test_every_cited_key_is_in_the_bibliography():
    keys = _bib_keys()
    pages = sorted([*BOOK.glob("*.ipynb"), *BOOK.glob("*.md")])
    cited = {p.name: _cited(p) for p in pages}
    missing = {name: sorted(c - keys) for name, c in cited.items() if c - keys}
    assert not missing, f"cited but not in references.bib: {missing}"
    assert set().union(*cited.values()), "no citation found at all: the pattern is broken"


def test_bibliography_keys_are_unique():
    text = (BOOK / "references.bib").read_text()
    found = re.findall(r"^@\w+\{([^,\s]+),", text, flags=re.M)
    assert len(found) == len(set(found)), sorted(k for k in found if found.count(k) > 1)


#: The methods each page uses, by the key of the work that introduced or implements them.
USED = {
    "11_uq.ipynb": {"saltelli2010", "jansen1999", "gamboa2014", "clopper1934", "hasofer1974", "rackwitz1978",
                    "herman2017", "baudin2017"},
    "12_scale.ipynb": {"chan1979"},
    "13_design.ipynb": {"hasofer1974", "rackwitz1978", "baudin2017"},
    "14_fe.ipynb": {"trinh2023", "mckenna2011", "dubourg2013", "echard2011", "echard2013"},
}


@pytest.mark.parametrize("page, keys", sorted(USED.items()))
def test_methods_are_cited_where_they_are_used(page, keys):
    assert keys <= _cited(BOOK / page), f"{page} does not cite {sorted(keys - _cited(BOOK / page))}"


def test_new_entries_carry_their_bibliographic_details():
    text = (BOOK / "references.bib").read_text()
    for key, must in {"saltelli2010": ("181", "259--270"), "jansen1999": ("117", "35--43"),
                      "gamboa2014": ("575--603",), "clopper1934": ("Biometrika", "404--413"),
                      "hasofer1974": ("100", "111--121"), "rackwitz1978": ("489--494",),
                      "herman2017": ("10.21105/joss.00097",), "baudin2017": ("Handbook of Uncertainty Quantification",),
                      "chan1979": ("STAN-CS-79-773",)}.items():
        entry = text.split("{" + key + ",", 1)[1].split("\n}", 1)[0]
        for m in must:
            assert m in entry, (key, m)
