"""Metrics, reports and figures from recorded runs and from the FIS."""
