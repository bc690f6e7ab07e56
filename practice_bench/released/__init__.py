"""Shipped suites as they were released, frozen as JSON (data only): versions the code no longer
builds, kept so that a new version can be measured against them (practice_bench/perf/suite_cost.py).
"""
