"""One verification case per module; each registers one function, ``run``, with
``verification.case.register`` (conventions: ``verification/case.py``; the matrix of all
cases: ``verification/CASES.md``)."""
