"""A third-party plugin, written as an outsider would: only ``gaframe``'s public API."""
