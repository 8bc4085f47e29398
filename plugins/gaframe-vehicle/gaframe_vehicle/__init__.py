"""The vehicle controller (the paper's section 4.1) as a gaframe plugin."""
