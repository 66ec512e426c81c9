"""Figures: each module draws one figure from tidy tables (never runs an engine)."""
