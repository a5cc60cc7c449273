"""Layer 0, the core: scenario, scene, frame and the one table of measures. Imports nothing of sa-qd."""
