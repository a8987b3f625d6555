"""Small shared tools of the applications: atomic writes, JSON-ready values, thread counts."""
