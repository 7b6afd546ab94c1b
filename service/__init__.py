"""HTTP API over refmodel (later issue)."""
