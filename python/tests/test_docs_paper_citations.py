"""The paper's numbers the guides cite are the paper's: each quotation below is on its docs page
and what it quotes is in the paper's text (../shared/paper beside the repository or $KESO_ASMC_PAPER: Lao & Chen
2024 as text), both compared with whitespace collapsed. The measured numbers beside them are
the generated blocks and phrases of test_docs_numbers.py."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAPER = pathlib.Path(os.environ.get(  # as in test_paper_findings.py
    "KESO_ASMC_PAPER", ROOT.parent / "shared" / "paper" / "lao-chen-2024-keso-asmc.txt"))
pytestmark = pytest.mark.skipif(not PAPER.exists(), reason=f"the paper's text is not at {PAPER} (KESO_ASMC_PAPER)")

# (page under docs/src, the docs' quotation, the paper's words for it)
CITATIONS = [
    ("guide/tuning.md", "its K1 = [38.356, 735.60, 325.10, 13115]", ["38.356", "735.60", "325.10", "13115"]),
    ("guide/tuning.md", "its K2 = [11.977, 71.726, −3.0109, 1311.5]", ["11.977", "71.726", "3.0109", "1311.5"]),
    ("guide/tuning.md", "Table 2: x1 mean 0.0917 mm with K1 against 0.4295 mm with K2", ["0.0917", "0.4295"]),
    ("guide/tuning.md", "the 0.05 s lag the paper reports", ["a slight time delay of 0.05s compared to LESO"]),
    ("guide/tuning.md", "The paper uses k_b = 200 (Section IV.C)", ["is set to 200, while λ_{ks} and λ_{ac}"]),
    ("guide/tuning.md", "The paper uses λ_ks = 100 and λ_ac = 30 (Section IV.C), and caps k_s at 8000",
     ["λ_{ks} and λ_{ac} are chosen as 100 and 30", "maximum permitted value (set to 8000 in the simulation)"]),
    ("guide/diagnostics.md", "at most 404 with the observer in the loop, 749 with known states",
     ["reduced significantly to 404", "maximum adaptive switching gain of 749"]),
    ("experiments.md", "the paper's gains (62, 3900, 0.61)", ["$k_p = 62$, $k_i = 3900$, $k_d = 0.61$"]),
]


def flat(text: str) -> str:
    return " ".join(text.split())


@pytest.mark.parametrize("page,quote,paper", CITATIONS, ids=[c[1][:40] for c in CITATIONS])
def test_the_guides_quote_the_papers_own_numbers(page, quote, paper):
    assert flat(quote) in flat((ROOT / "docs" / "src" / page).read_text()), f"{page} no longer says: {quote}"
    text = flat(PAPER.read_text())
    for words in paper:
        assert flat(words) in text, f"not in the paper: {words}"
