"""The seed paper (Hamed, Tesfa, Gu and Ball): its cases, its reported figures and their
reproduction.

* :mod:`.cases` — Table 3's cases A–D and the reported results;
* :mod:`.reproduce` — ``fullcar reproduce``: the model's figures beside the reported ones;
* :mod:`.explorer` — which assumption would bring the model near the reported figures;
* :mod:`.example` — the synthetic example recording shipped in ``static/``.
"""
