"""apfplan."""
