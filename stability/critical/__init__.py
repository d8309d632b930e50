"""The paper's exact method for three contacts (critical curves, Sections III and IV)."""
