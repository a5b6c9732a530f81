"""mm_dynamics."""
