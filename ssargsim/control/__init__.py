"""Motion: differential IK with mink and the pick-and-place executor."""
