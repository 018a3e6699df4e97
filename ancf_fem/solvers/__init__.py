"""The analyses: one Newton loop and the static, arc-length, critical-point, modal and dynamic solvers."""
