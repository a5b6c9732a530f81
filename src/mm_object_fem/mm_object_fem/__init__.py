"""mm_object_fem."""
