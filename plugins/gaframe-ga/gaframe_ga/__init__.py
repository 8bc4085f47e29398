"""The generational GA engine and its variation operators, as a gaframe plugin.

Importing the package imports nothing else: the registry loads ``gaframe_ga.plugin``,
and a run imports ``gaframe_ga.engine`` and ``gaframe_ga.operators`` when it uses them.
"""
