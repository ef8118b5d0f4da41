"""Thin entry points kept for ``python -m agents.train`` / ``python -m agents.evaluate`` from
the repository root. The code lives in the installed package, :mod:`flagellum.agents`
(``flagellum train`` / ``flagellum evaluate`` work from anywhere after ``make build``).
"""
