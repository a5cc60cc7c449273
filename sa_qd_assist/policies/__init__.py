"""Layer 1, the assistance policies (hindsight optimization, blending) on the core."""
