"""Aiding, trades wing: the navigation architectures and their trade tables, the published cases.

``trades`` runs every architecture of a case, ``summary`` reads its summary numbers (numpy only,
for the summary and report jobs); ``published`` holds the published results the
study reproduces. Imports the filter and models wings of :mod:`lunarnav.aiding`, never the
Monte Carlo (``docs/architecture.md``).
"""
