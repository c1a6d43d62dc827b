"""Helpers of the fuzz suite: mutations, independent record counts, the contract checker.

``tests/fuzz`` is on pytest's ``pythonpath`` so the test modules import ``fuzzkit``.
"""
