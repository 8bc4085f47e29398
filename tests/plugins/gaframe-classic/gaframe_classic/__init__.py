"""A third-party plugin frozen as written for gaframe 0.1 (see plugin.py)."""
