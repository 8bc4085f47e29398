"""A plugin with two kinds of trouble."""
