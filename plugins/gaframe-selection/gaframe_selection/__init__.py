"""Selection schemes for gaframe (``gaframe_selection.schemes``), each a registered component."""
