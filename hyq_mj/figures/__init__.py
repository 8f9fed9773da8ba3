"""Figures (matplotlib's object API, no global state) and headless video."""
