"""The side-scrolling action game (the paper's section 4.2) as a gaframe plugin."""
