"""Headless rendering of grasp videos with the analytic finger drawn as a ghost."""
