"""The generational GA engine and its variation operators, as a gaframe plugin."""

from gaframe_ga.engine import GenerationalGA
from gaframe_ga.operators import BitFlip, EntryMutation, OnePoint, TwoPoint, Uniform

__all__ = ["GenerationalGA", "BitFlip", "EntryMutation", "OnePoint", "TwoPoint", "Uniform"]
