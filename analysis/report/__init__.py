"""The report: figure kinds and their plotting functions, the claims table, the front
page.

May import every other room; nothing of the analysis imports it.
"""
