"""One module per chapter that needs its own sentences, record selections or tables; each sentence chooses its
wording from the numbers it states (tested on both sides of each threshold in ``tests/book/test_wording.py``).

- :mod:`.ch00_intro`: the front page's summary of the paper's misprints (chapter 1's count);
- :mod:`.ch02_simulation`: the simulation's verdict (the Monte Carlo reproduced, its cost not) and the note on its times;
- :mod:`.ch03_kl_convergence`: the sentences on the truncation orders and the verdict;
- :mod:`.ch05_training`: the trainer's stated defaults, the testing rows' labels, the verdict;
- :mod:`.ch10_surrogates`: the comparison's sentences, selections of its records and its tables;
- :mod:`.ch11_uq`: the UQ chapter's sentences and parameter checks;
- :mod:`.ch12_scale`: the words of the sweep-against-small-sample comparison;
- :mod:`.ch13_design`: the design chapter's sentences (cost, accuracy, certificates, the curve's physics).

Sentences several chapters share are in :mod:`cranelib.book.wording`.
"""
