"""Evaluation: the paper's experiments in simulation, fault injection and benchmarks.

Used by ``arianna eval`` and ``arianna bench``; nothing here is needed at navigation time.
"""
