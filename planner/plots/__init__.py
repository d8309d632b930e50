"""PNG figures of regions and critical curves."""
