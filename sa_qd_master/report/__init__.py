"""Layer 5, the report of finished runs, split by job."""
