"""Each formula of the chapter, written once, and the arithmetic it runs in.

Takes numbers of any arithmetic (float64, numpy arrays, Fraction, mpmath, sympy symbols); gives the
chapter's quantities: the formulas (``algebra``), their sympy derivation (``expressions``) and the code
printed from it (``codegen`` -> ``generated``), float64's standard model (``floats``) and the chamber code
(``chambers``). Imports nothing else of the runtime.
"""
