"""Analyses of the assembled system: static, trim, modes, stability, flutter, shapes."""
