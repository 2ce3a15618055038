"""Reporting: the tables (summary -> aggregate -> render) and the figures."""
