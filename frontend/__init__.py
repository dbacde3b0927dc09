"""Viser scene for guides and reviewers (built in a later issue); imports ``core`` only."""
