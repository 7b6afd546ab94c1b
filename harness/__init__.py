"""LIGGGHTS cross-check harness (later issue)."""
