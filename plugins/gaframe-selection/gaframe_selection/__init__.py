"""Selection schemes for gaframe, each a separately registered component."""

from gaframe_selection.schemes import Rank, Roulette, Tournament, Truncation

__all__ = ["Rank", "Roulette", "Tournament", "Truncation"]
