"""Figures in the spirit of the paper's (needs the ``plot`` extra: matplotlib)."""
