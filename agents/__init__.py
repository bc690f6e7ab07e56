"""Learners, networks and practice methods of practice-bench."""
