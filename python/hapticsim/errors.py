class HapticsimError(Exception):
    """Base of the errors hapticsim raises for bad input."""
