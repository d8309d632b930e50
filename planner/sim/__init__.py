"""MuJoCo physics checks."""
