"""The two models of the two-material cell (linear nonlocal, fluidity with
the measured μ(I)) and what they share (``cell``; the finite-volume
operator, ``finite_volume``).  Built on
``pipeline.analysis``; see ``NONLOCAL_MODEL.md``."""
