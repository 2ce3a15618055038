"""Measurement tools a run does not need: benchmarks, the TL freeze measurement, diagnostics."""
