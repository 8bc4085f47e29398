"""The map navigator (the paper's sections 3 and 4.3) as a gaframe plugin."""
