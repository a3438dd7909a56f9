"""Batch runs over seeds and conditions, thesis metrics with confidence intervals, plots, reports."""
