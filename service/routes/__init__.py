"""Thin route modules: each parses, calls refmodel, and shapes the answer."""
