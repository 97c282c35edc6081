"""Reads the store: indicators, statistics, tables, figures, report."""
