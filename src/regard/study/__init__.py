"""Experiment protocols, evaluations, statistics, reports and plots."""
