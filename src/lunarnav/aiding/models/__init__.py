"""Aiding, models wing: the filter's state layout, the measurement kinds and their compiled functions.

The error state (``states``), the radiometric measurement kinds and budgets
(``measurements``), the rover's own sensors (``rover``), the synthetic radio sources
(``sources``), the compiled measurement functions shared by truth and filter
(``_observation_kernels``), the epoch-by-epoch radio fixes (``radiofix``) and their DOPs
(``dilution``). The lowest wing of :mod:`lunarnav.aiding` (``docs/architecture.md``): imports no other wing.
"""
