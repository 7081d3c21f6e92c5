"""Synthetic road scenes with known truth: the demo data, the test data and the bench data."""
