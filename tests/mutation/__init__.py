"""The mutation run: how well each core module's tests catch plausible one-line bugs.

``catalogue`` chooses and makes the mutants, ``mutants.py`` runs them (one test
each, on every core through pytest-xdist), ``report`` writes docs/mutation.md.
"""
