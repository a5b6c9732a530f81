"""mm_controller."""
