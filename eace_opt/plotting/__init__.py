"""Matplotlib figures, one module per topic; functions take data and an optional Axes."""
