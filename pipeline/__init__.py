"""Run sets, run cache, analysis and I -> 0 extrapolation for granular-shear.

Run as ``/usr/bin/python3 -m pipeline {run,status,analyse} --profile NAME``
from the repository root; see ``pipeline/README.md``.
"""
