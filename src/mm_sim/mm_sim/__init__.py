"""mm_sim."""
