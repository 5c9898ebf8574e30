"""Benchmark bookkeeping: attempt outcomes, completion and declutter rates, result tables."""
