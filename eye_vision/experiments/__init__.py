"""Single-frame experiments of the thesis (chapters III-IV), each a pure function returning
a result object (tables + images), plus :func:`run_all` which writes them.
"""
